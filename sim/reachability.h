#pragma once
/// @file
/// Ground-truth reachability of a scene's goal: A* (nav/astar_planner.h) from the robot's start
/// to the goal on the scene's occupancy grid (sim/occupancy_grid.h) grown by the robot's radius,
/// i.e. in the configuration space of the robot's centre (DESIGN.md, "Ground truth the simulator
/// owns"). `fbn scene check` compares it with a scene's `expect.goal_reachable`; the scene
/// generator (sim/scene_generator.h) verifies every scene it writes with it.
///
/// The grid is 8-connected without corner cutting; a cell is occupied when its centre lies
/// within the inflation of a footprint or a wall. A passage of width w is open for the robot's
/// centre when w − 2·inflate_m spans at least a cell or so: keep resolution_m a fraction of the
/// narrowest passage that matters (the library's corridor leaves the centre 0.10 m: 5 cells at
/// the default 0.02 m).

#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "sim/scene.h"

namespace fbn::sim {

/// The default cell edge of the ground-truth test, metres.
inline constexpr double kReachabilityResolution_m = 0.02;
/// The default tolerance of the simplified path (GroundTruthPath::waypoints_W), metres: a
/// waypoint is kept where the A* path strays farther than this from the straight line.
inline constexpr double kPathSimplifyTolerance_m = 0.10;

struct ReachabilityOptions {
  double resolution_m = kReachabilityResolution_m;
  /// Obstacles and walls are grown by this, metres; negative: by the scene's robot.radius_m.
  double inflate_m = -1.0;
  double simplify_tolerance_m = kPathSimplifyTolerance_m;
};

enum class ReachabilityStatus {
  kReachable,     ///< A* found a path
  kStartBlocked,  ///< the start cell is occupied (or outside the grid)
  kGoalBlocked,   ///< the goal cell is occupied (or outside the grid)
  kNoPath,        ///< start and goal are free but not joined
};

/// "reachable", "start blocked", "goal blocked", "no path".
std::string_view ReachabilityStatusName(ReachabilityStatus status);

struct GroundTruthPath {
  ReachabilityStatus status = ReachabilityStatus::kNoPath;
  double resolution_m = 0.0;  ///< the grid the test used
  double inflate_m = 0.0;     ///< the growth it used
  /// Octile length of the A* path in metres (√2 cells per diagonal step); negative unless
  /// reachable.
  double length_m = -1.0;
  /// The A* path simplified (Douglas–Peucker, ReachabilityOptions::simplify_tolerance_m) to a
  /// polyline of cell centres in W, start first, goal last; empty unless reachable.
  std::vector<Eigen::Vector2d> waypoints_W;

  bool reachable() const { return status == ReachabilityStatus::kReachable; }
  /// Where the simplified path turns: waypoints_W.size() − 2 (0 unless reachable).
  int turns() const;
};

/// Runs the test on the grid MakeOccupancyGrid(scene, options.resolution_m, inflate) with
/// inflate = options.inflate_m, or the scene's robot.radius_m when that is negative. Throws
/// std::invalid_argument unless resolution_m > 0 and simplify_tolerance_m ≥ 0 (both finite).
/// Memory: about 30 bytes a cell (a 20 × 20 m room at 0.02 m is 10⁶ cells).
GroundTruthPath FindGroundTruthPath(const Scene& scene, const ReachabilityOptions& options = {});

/// FindGroundTruthPath(scene, options).reachable().
bool GoalReachable(const Scene& scene, const ReachabilityOptions& options = {});

}  // namespace fbn::sim
