#pragma once
/// @file
/// A simulator's ground truth as the robot link carries it (docs/remote.md, "Ground truth"):
/// simulation only. When two processes share one simulated scene — `fbn robot-server --robot
/// sim:S` and `fbn camera-server --camera sim:S` — the camera's simulator follows the robot
/// server's: before each frame it asks for the base's true pose, the simulated time and the
/// obstacles' poses (boxes can be pushed). The navigator never asks: it navigates without
/// ground truth.
///
/// This header is light (Eigen and nav/ only) so the servers' options and the clients can name
/// the value without the codec; robot/remote never includes sim/ — the CLI fills a SimTruth
/// from sim::World.

#include <vector>

#include <Eigen/Geometry>

#include "nav/pose2.h"

namespace fbn::robot::remote {

/// The most obstacle poses one SimTruthReply carries; a scene holds at most sim::kMaxObstacles
/// (246), far fewer.
inline constexpr int kMaxTruthObstacles = 4096;
/// How far from unit an obstacle's rotation may be: a quaternion on the wire within this of
/// norm 1 (it is normalised on decoding), and before encoding a rotation matrix R with every
/// entry of RᵀR − I within this and det R > 0.
inline constexpr double kUnitRotationTolerance = 1e-6;

/// The simulator's state as the robot server's world holds it, all in the scene's world frame W.
struct SimTruth {
  nav::Pose2 pose_W;    ///< the base's true pose (sim::World::ground_truth_pose()); finite
  double time_s = 0.0;  ///< simulated time (sim::World::time_s()); finite, ≥ 0
  /// X_WO of each obstacle in scene order (sim::World::obstacle_poses_W()): finite translations
  /// (metres) and rotations; at most kMaxTruthObstacles.
  std::vector<Eigen::Isometry3d> obstacles_W;
};

}  // namespace fbn::robot::remote
