#pragma once
/// @file
/// fbn servers and emulators as child processes for the end-to-end tests: started on a free
/// loopback port (PORT 0), the endpoint read from the line the process prints at start.

#include <chrono>
#include <optional>
#include <regex>
#include <string>
#include <thread>

#include "tests/robot/fbn_process.h"

namespace fbn::test {

/// How long a server or emulator may take to print its endpoint: it builds a simulated world
/// (half a second) first.
inline constexpr double kServerStart_s = 20.0 * kSanitizerSlack;

/// Waits until `process` has printed a line matching `pattern` (its first group captured) or
/// `timeout_s` passed; the capture, or nullopt.
inline std::optional<std::string> AwaitOutput(FbnProcess& process, const std::string& pattern,
                                              double timeout_s = kServerStart_s) {
  const std::regex re(pattern);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    std::smatch m;
    const std::string& text = process.output();
    if (std::regex_search(text, m, re)) return m[1].str();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return std::nullopt;
}

/// The endpoint a server prints at start ("... on tcp://127.0.0.1:40123, ...").
inline std::optional<std::string> AwaitEndpoint(FbnProcess& process, const std::string& prefix) {
  return AwaitOutput(process, prefix + "[^\\n]* on (tcp://127\\.0\\.0\\.1:[0-9]+)");
}

/// The numbers of the ground-truth line fbn b12-emulator and fbn robot-server (sim:) print when
/// they stop (GroundTruthText, robot/cli/cli.h).
struct PrintedGroundTruth {
  double goal_distance_m = -1.0;
  int collisions = -1;
  double path_length_m = -1.0;
};

inline std::optional<PrintedGroundTruth> ParsePrintedGroundTruth(const std::string& output) {
  const std::regex re(
      "ground truth: [^\\n]*; ([0-9.]+) m from the scene's goal; ([0-9]+) collisions; path "
      "([0-9.]+) m");
  std::smatch m;
  if (!std::regex_search(output, m, re)) return std::nullopt;
  return PrintedGroundTruth{std::stod(m[1].str()), std::stoi(m[2].str()), std::stod(m[3].str())};
}

}  // namespace fbn::test
