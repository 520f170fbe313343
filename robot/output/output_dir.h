#pragma once
/// @file
/// Outputs written whole or not at all: a folder (OutputDir) or a single file (OutputFile).
///
/// The contract (docs/cli.md, "Output guarantees"):
///   - Locked: while an output is being made, its lock file (`.NAME.lock` beside it; inside the
///     folder for an in-place one) is held with flock(); a second fbn asking for the same output
///     is refused at once with InputError (exit 2) naming the path and the holder's pid.
///   - Staged beside the target, on its file system: `.NAME.partial-PID` next to it, or, when
///     the target folder is a mount point or holds the working folder (it cannot be renamed),
///     `.fbn-partial-PID` inside it (an "in-place" output).
///   - Checked: every write, fsync and close is checked; a failure (a full disk, an I/O error)
///     throws OutputError (exit 1) naming the file and the reason.
///   - Committed only when complete: Commit() fsyncs every staged file and folder, then puts the
///     result in place: a rename onto an absent target, an atomic exchange with an existing one
///     (renameat2 RENAME_EXCHANGE; the old result is then removed), entry by entry for an
///     in-place folder. A previous result is replaced whole, never merged.
///   - Refusing to destroy: an existing target folder is replaced only if it is empty or holds
///     a previous fbn result (the marker file kOutputMarker, which Commit() writes); anything
///     else is InputError. An existing target file is replaced; a target that is a folder where
///     a file is expected (or anything else not a regular file) is InputError.
///   - Leaving nothing behind: without Commit() (bad input found late, an exception), on
///     SIGINT/SIGTERM/SIGHUP/SIGQUIT, and when the process dies in any other way (the reaper of
///     robot/output/exit_cleanup.h), the staging, the lock and the parent folders this object
///     created are removed, and the target is left as it was.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "robot/output/exit_cleanup.h"

namespace fbn::robot {

/// An output could not be written after the work was done (disk full, permission, I/O error):
/// the fbn program exits 1 and prints the message, which names the file.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The file Commit() adds to every output folder; its presence marks a folder fbn may replace.
inline constexpr std::string_view kOutputMarker = ".fbn-output";

namespace output_detail {
/// The claim on one output path: the resolved target, the parent folders created for it, the
/// lock. Shared by OutputDir and OutputFile.
class Claim {
 public:
  /// `what` names the target in messages ("output folder", "output file").
  Claim(const std::filesystem::path& target, std::string what, bool folder);
  ~Claim();
  Claim(const Claim&) = delete;
  Claim& operator=(const Claim&) = delete;

  const std::filesystem::path& absolute() const { return absolute_; }
  const std::string& what() const { return what_; }
  bool existed() const { return existed_; }
  bool in_place() const { return in_place_; }
  /// The parent folders stay: they now hold the committed result.
  void KeepParents();
  void ReleaseLock();

 private:
  void ResolveTarget(const std::filesystem::path& target, bool folder);
  void CreateParents();
  void RemoveCreatedParents();
  void TakeLock(const std::filesystem::path& lock_path);

  std::string what_;
  std::filesystem::path shown_;  ///< the target as the user named it, for messages
  std::filesystem::path absolute_;
  bool existed_ = false;
  bool in_place_ = false;
  std::vector<std::filesystem::path> created_parents_;  ///< outermost first
  std::vector<CleanupRegistration> parent_registrations_;
  std::filesystem::path lock_path_;
  int lock_fd_ = -1;
  CleanupRegistration lock_registration_;
};
}  // namespace output_detail

/// A folder output. Construct it after the arguments are checked and before the work, so that a
/// locked or unusable target is refused before any time is spent.
class OutputDir {
 public:
  /// Claims `target` (see the file comment). Throws InputError (robot/cli/cli.h: bad input, exit 2)
  /// when `target` is empty, exists and is not a folder, is a dangling symbolic link, holds files
  /// that are not a previous fbn result, is locked by another fbn process, or when its parent
  /// folders or staging folder cannot be created.
  explicit OutputDir(std::filesystem::path target);
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  /// Writes `bytes` to `relative` (a relative path without "..") in the staging folder, parent
  /// folders created; every write and the close checked. Throws OutputError on failure.
  void Write(const std::filesystem::path& relative, std::string_view bytes) const;

  /// The staging path of `relative`, parent folders created, for writers that need a path (a
  /// child process's --out, its logs). Whatever is written there is fsynced by Commit().
  std::filesystem::path File(const std::filesystem::path& relative) const;

  /// Puts the staged result in place (see the file comment). Throws OutputError on I/O failure
  /// (the target is then left as it was, except for an in-place folder already half replaced).
  void Commit();

  /// The target as the user named it (for messages).
  const std::filesystem::path& target() const { return target_; }
  /// The staging folder, for a child process that makes its own output below it (fbn suite's
  /// runs); nothing is created.
  const std::filesystem::path& staging_folder() const { return staging_; }

 private:
  void CommitByRename();
  void CommitInPlace();

  std::filesystem::path target_;
  output_detail::Claim claim_;
  std::filesystem::path staging_;
  CleanupRegistration staging_registration_;
  bool committed_ = false;
};

/// A single-file output (fbn flow --out F.flo, fbn scene grid --out G.png, fbn suite --junit).
/// Staged as `.NAME.partial-PID` beside it and renamed onto it by Commit().
class OutputFile {
 public:
  /// Claims `target`. Throws InputError when it is empty, is a folder, is something other than
  /// a regular file (a device, a FIFO), is a dangling symbolic link, is locked by another fbn
  /// process, or its parent folders cannot be created.
  explicit OutputFile(std::filesystem::path target);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  /// Stages the whole content (checked as OutputDir::Write) and renames it onto the target.
  void Commit(std::string_view bytes);

  const std::filesystem::path& target() const { return target_; }

 private:
  std::filesystem::path target_;
  output_detail::Claim claim_;
  std::filesystem::path staging_;
  CleanupRegistration staging_registration_;
  bool committed_ = false;
};

}  // namespace fbn::robot
