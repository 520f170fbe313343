#pragma once
/// @file
/// `fbn run`: the FBN cycle (robot/navigator/navigator.h) driving the simulated B12 through a
/// scene, measured against the simulator's ground truth, with the paper's eight panels per cycle, a
/// top-down map, metrics.json and report.html (docs/run.md lists the files and the metrics).
///
/// The navigator sees only the HAL (camera frames, odometry, bumps); ground truth — the rendered
/// depth and labels, the true poses, contacts — is read beside it for the metrics alone.

#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "robot/navigator/navigator.h"
#include "robot/output/output_dir.h"
#include "sim/scene.h"

namespace fbn::robot {

struct SceneRunOptions {
  /// The navigator's settings: the defaults, NavigatorOptions::ForBasicObstacleMap() or a
  /// settings file's (robot/navigator/navigator_settings.h). The run replaces goal_radius_m and
  /// max_cycles by the scene's expect block's (kNavigatorGoalRadiusFraction of its radius) and
  /// records the settings it used in metrics.json ("navigator_settings").
  NavigatorOptions navigator;
  /// Write the eight panels of every imaging cycle (cycles/NN/*.png).
  bool panels = true;
  /// Told one line per cycle as it ends (for progress); may be empty.
  std::function<void(const std::string&)> progress;
};

/// Metrics of the obstacle map against the label image are taken on pixels whose true depth is
/// at most this, metres (the range the obstacle stage is specified for).
inline constexpr double kObstacleScoringRange_m = 3.0;

/// Runs the scene and writes everything into `out` (not committed: the caller commits).
/// Returns metrics.json's content. Throws std::invalid_argument for a scene the simulator
/// rejects or bad options.
nlohmann::json RunScene(const sim::Scene& scene, const SceneRunOptions& options, OutputDir& out);

/// The length of the shortest collision-free path of the robot's centre from the scene's start
/// to its goal (8-connected A* without corner cutting on the occupancy grid grown by the robot's
/// radius, `resolution_m` cells), metres; a negative value when there is none.
double OptimalPathLength_m(const sim::Scene& scene, double resolution_m);

}  // namespace fbn::robot
