#pragma once
/// @file
/// Runs the fbn program as a user would, for the CLI tests: exit code and combined output.

#include <sys/wait.h>

#include <array>
#include <cstddef>
#include <cstdio>
#include <string>

namespace fbn::test {

struct FbnRun {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};

/// Runs `fbn ARGS` (the binary under test, FBN_BINARY_PATH) through the shell.
inline FbnRun RunFbn(const std::string& args) {
  const std::string cmd = std::string(FBN_BINARY_PATH) + " " + args + " 2>&1";
  FbnRun r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// How often `needle` occurs in `text`, not overlapping.
inline std::size_t CountOccurrences(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos;
       at = text.find(needle, at + needle.size())) {
    ++n;
  }
  return n;
}

}  // namespace fbn::test
