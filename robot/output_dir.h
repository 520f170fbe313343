#pragma once
/// @file
/// An output folder that is written whole or not at all.
///
/// Files go into a hidden staging folder beside the target (`.DIR.partial-PID`); Commit() moves
/// them into DIR (created if absent, files of the same name replaced). If the object is
/// destroyed without Commit() — bad input found late, an exception — the staging folder is
/// removed and DIR is left as it was.

#include <filesystem>
#include <string>

namespace fbn::robot {

class OutputDir {
 public:
  /// Throws InputError (robot/cli.h: bad input, exit 2) when `target` is empty, exists and is
  /// not a folder, or its staging folder cannot be created beside it.
  explicit OutputDir(std::filesystem::path target);
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  /// The path to write `relative` to (inside the staging folder); parent folders are created.
  std::filesystem::path File(const std::filesystem::path& relative) const;

  /// Moves everything staged into the target folder. Throws std::runtime_error on I/O failure.
  void Commit();

  const std::filesystem::path& target() const { return target_; }

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace fbn::robot
