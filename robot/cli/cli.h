#pragma once
/// @file
/// The fbn command line: subcommand registration. The exit-code contract and InputError are in
/// robot/common/input_error.h.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "robot/common/input_error.h"
#include "sim/motion_script.h"
#include "sim/scene.h"

namespace fbn::robot {

/// The value of `--obstacle-map` (fbn run, fbn suite): true for "checked", false for "basic";
/// throws InputError naming the option otherwise.
bool PlanOnCheckedObstacles(const std::string& obstacle_map);

/// A command that has done its work and reports its outcome only by the exit status (fbn suite
/// with unmet expectations exits 1): main() returns status() and prints nothing more.
class ExitStatus : public std::exception {
 public:
  explicit ExitStatus(int status) : status_(status) {}
  int status() const { return status_; }
  const char* what() const noexcept override { return "exit status requested"; }

 private:
  int status_;
};

/// Each Add*Command registers a subcommand on `app`; the callback it installs does the work and
/// throws InputError for bad input.
void AddSceneCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddSimulateCommand(CLI::App& app);
void AddDriveCommand(CLI::App& app);
void AddFlowCommands(CLI::App& app);  ///< flow, flow-eval, depth (robot/cli/cli_flow.cc)
void AddPlanCommand(CLI::App& app);
void AddB12EmulatorCommand(CLI::App& app);
void AddRunCommand(CLI::App& app);       ///< robot/cli/cli_run.cc
void AddNavigateCommand(CLI::App& app);  ///< fbn navigate (robot/cli/cli_navigate.cc)
/// fbn camera-server, fbn robot-server (robot/cli/cli_servers.cc)
void AddServerCommands(CLI::App& app);
void AddSuiteCommand(CLI::App& app);  ///< fbn suite (robot/cli/cli_suite.cc, docs/suite.md)
/// fbn navigator defaults, fbn navigator check (robot/cli/cli_navigator.cc)
void AddNavigatorCommand(CLI::App& app);

/// "ground truth: pose (x, y) m, yaw deg in the scene's frame; d m from the scene's goal; N
/// collisions; path L m; t s": what fbn b12-emulator and fbn robot-server print of a simulated
/// base when they stop (the end-to-end tests read it).
std::string GroundTruthText(const sim::Pose2& pose_W, const Eigen::Vector2d& goal_W, int collisions,
                            double path_length_m, double time_s);

/// The --help text of every --out output folder (docs/cli.md, "Output guarantees").
inline constexpr const char* kOutFolderHelp =
    "Output folder, written whole or not at all; replaces an earlier fbn result whole, refuses a "
    "folder holding other files";

/// Parses a "WxH" size such as 320x240; throws InputError naming `what` otherwise.
std::pair<int, int> ParseSize(const std::string& text, const std::string& what);

/// Command-line overrides of a scene's camera and noise, shared by the commands that render.
/// LoadSceneWithOverrides() checks them as a scene file's values are checked: the resolution one
/// of sim::kSupportedResolutions, the seed a whole number in [0, 2^64 − 1] (as text, so "-1"
/// cannot wrap), the noise in [0, sim::kMaxImageSigma], each odometry sigma in
/// [0, sim::kMaxOdometrySigma].
struct SceneOverrides {
  std::optional<std::string> resolution;  ///< "WxH"; absent keeps the scene's
  std::optional<std::string> seed;        ///< absent keeps the scene's noise.seed
  std::optional<double> image_sigma;
  /// "T,R": noise.odometry's translation_sigma_m and rotation_sigma_rad.
  std::optional<std::string> odometry_noise;
  /// Registers --resolution, --seed, --noise and --odometry-noise on `command`.
  void AddOptions(CLI::App& command);
};

/// "T,R" of --odometry-noise: noise.odometry's translation_sigma_m and rotation_sigma_rad, each in
/// [0, sim::kMaxOdometrySigma]; throws InputError naming the option otherwise.
sim::OdometryNoiseSpec ParseOdometryNoise(const std::string& text);

/// Loads a scene file (SceneError on bad input) and applies the overrides (InputError on bad
/// values).
sim::Scene LoadSceneWithOverrides(const std::string& file, const SceneOverrides& overrides);

/// Parses a motion script, turning its error into an InputError that names the option.
std::vector<sim::MotionStep> ParseMotionOption(const std::string& script,
                                               const std::string& option);

}  // namespace fbn::robot
