#pragma once
/// @file
/// What a process must remove if it ends before it is done with it: output staging folders,
/// lock files, the folders it created to hold them (docs/cli.md, "Output guarantees").
///
/// Two mechanisms share one table of registered paths, so that nothing is left behind on any
/// exit:
///   - a handler for SIGINT, SIGTERM, SIGHUP and SIGQUIT (InstallSignalCleanup()) removes the
///     registered paths, then ends the process by the signal (exit status 128 + S in a shell);
///   - a reaper process, started at the first registration, waits for this process to end, by
///     any cause (SIGKILL, a crash, the OOM killer), and then removes what is still registered.
/// The table lives in memory shared with the reaper; both the handler and the reaper use system
/// calls only (no allocation, no locks), so they are async-signal-safe.
///
/// Commands that stop on a signal of their own accord (fbn suite, fbn b12-emulator) install
/// their own handlers over these; their staging is then removed as their stack unwinds, and the
/// reaper still covers SIGKILL.

#include <filesystem>

namespace fbn::robot {

/// What is done to a registered path when the process ends early.
enum class CleanupKind {
  kRemoveTree,     ///< a staging folder or file: removed with everything in it
  kReleaseLock,    ///< an output lock file: unlinked unless another live process holds it
  kRemoveIfEmpty,  ///< a folder created to hold an output: removed only if empty
};

/// Installs the cleanup handler for SIGINT, SIGTERM, SIGHUP and SIGQUIT. Called once, first
/// thing in main().
void InstallSignalCleanup();

/// A path registered for cleanup while the object lives. Paths are cleaned in the reverse order
/// of registration (the newest first), so a staging folder goes before its lock and the folders
/// that hold it. Throws std::runtime_error if the table is full or the reaper cannot start.
class CleanupRegistration {
 public:
  CleanupRegistration() = default;
  CleanupRegistration(const std::filesystem::path& absolute_path, CleanupKind kind);
  ~CleanupRegistration();
  CleanupRegistration(CleanupRegistration&& other) noexcept;
  CleanupRegistration& operator=(CleanupRegistration&& other) noexcept;
  CleanupRegistration(const CleanupRegistration&) = delete;
  CleanupRegistration& operator=(const CleanupRegistration&) = delete;

  /// Forgets the path: it is no longer cleaned (it was committed, or cleaned by its owner).
  void Release();

 private:
  void* table_ = nullptr;  ///< the table the slot is in (robot/output/exit_cleanup.cc)
  int slot_ = -1;
  int owner_pid_ = 0;  ///< a forked child never releases its parent's slot
};

/// Removes `path` and everything below it using system calls only (safe in a signal handler and
/// in a forked child); a missing path is not an error. Returns false if something could not be
/// removed. Also used by OutputDir for ordinary removal, so the two agree.
bool RemoveTreeNow(const char* path);

}  // namespace fbn::robot
