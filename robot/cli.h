#pragma once
/// @file
/// The fbn command line: subcommand registration and the exit-code contract.
///
/// Exit codes: 0 success; 2 bad input (arguments, scene files, images, motion scripts) with a
/// message naming what and where; 1 an internal failure. Subcommands report bad input by
/// throwing InputError (or fbn::sim::SceneError), which main() maps to 2.

#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace fbn::robot {

inline constexpr int kExitOk = 0;
inline constexpr int kExitInternal = 1;
inline constexpr int kExitBadInput = 2;

/// Bad input from the user: a message that names what and where.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Each Add*Command registers a subcommand on `app`; the callback it installs does the work and
/// throws InputError for bad input.
void AddSceneCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddSimulateCommand(CLI::App& app);

/// Parses a "WxH" size such as 320x240; throws InputError naming `what` otherwise.
std::pair<int, int> ParseSize(const std::string& text, const std::string& what);

}  // namespace fbn::robot
