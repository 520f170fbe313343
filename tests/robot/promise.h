#pragma once
/// @file
/// The checks shared by the promise tests (tests/robot/promise_*_test.cc): a scratch folder per
/// test, and "this command is bad input" as docs/cli.md promises it.

#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <system_error>
#include <vector>

#include <gtest/gtest.h>

#include "tests/robot/fbn_process.h"

namespace fbn::test {

/// The exit status of bad input (robot/cli/cli.h).
inline constexpr int kExitBadInputStatus = 2;

/// A FreshTestDir for one test, removed (with its parent, once empty) when the test ends.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name) : path_(FreshTestDir(name)) {}
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
    std::filesystem::remove(path_.parent_path(), ec);  // only if empty: others may use it
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// "fbn 'ARG' 'ARG' ...", for messages.
inline std::string CommandLine(const std::vector<std::string>& args) {
  std::string command = "fbn";
  for (const std::string& a : args) command += " '" + a + "'";
  return command;
}

/// Runs fbn in `dir` and checks the promise for bad input: exit 2 (never a signal, never the
/// time limit), within kPromiseTime_s and kPromiseMemory_MB, a message holding every one of
/// `message_parts`, and `dir` exactly as before. `address_space_limit_bytes` as FbnProcess's.
inline ProcessEnd ExpectBadInput(const std::vector<std::string>& args,
                                 const std::filesystem::path& dir,
                                 const std::vector<std::string>& message_parts,
                                 std::uint64_t address_space_limit_bytes = 0) {
  const std::set<std::string> before = TreeListing(dir);
  const ProcessEnd end = RunFbnLimited(args, 2.0 * kPromiseTime_s, dir, address_space_limit_bytes);
  const std::string command = CommandLine(args);
  EXPECT_FALSE(end.timed_out) << command << ": " << end.Describe();
  EXPECT_EQ(end.signal, 0) << command << ": " << end.Describe();
  EXPECT_EQ(end.exit_code, kExitBadInputStatus) << command << ": " << end.Describe();
  EXPECT_LT(end.wall_time_s, kPromiseTime_s) << command << ": " << end.Describe();
  EXPECT_LT(end.peak_rss_MB, kPromiseMemory_MB) << command << ": " << end.Describe();
  for (const std::string& part : message_parts) {
    EXPECT_NE(end.output.find(part), std::string::npos)
        << command << ": the message should say \"" << part << "\"; " << end.Describe();
  }
  EXPECT_EQ(TreeListing(dir), before) << command << " left something behind";
  return end;
}

}  // namespace fbn::test
