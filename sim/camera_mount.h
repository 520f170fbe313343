#pragma once
/// @file
/// Where the camera sits: the pose X_BC of the camera optical frame C in the robot frame B, and
/// the camera's pose in the world X_WC = X_WB·X_BC.
///
/// Robot frame B (docs/frames.md): origin on the floor below the robot's axis, x along the
/// top-plate heading (the direction a translate moves; the steering of the synchronous drive),
/// y left, z up. The camera is screwed to the top plate, so it turns with rotate commands.
/// Optical frame C: z forward along the optical axis, x right, y down. At zero tilt z_C = x_B,
/// x_C = −y_B, y_C = −z_B; a tilt t pitches the camera down about y_B.

#include <Eigen/Geometry>

#include "nav/calibration.h"
#include "nav/pose2.h"
#include "sim/scene.h"

namespace fbn::sim {

/// X_BC for a camera mount (height above the floor, forward offset, downward tilt).
Eigen::Isometry3d CameraInRobot(const CameraMountSpec& mount);

/// X_WB for a planar pose (nav/pose2.h).
using nav::RobotInWorld;

/// X_WC = X_WB · X_BC.
Eigen::Isometry3d CameraInWorld(const Pose2& robot_pose_W, const CameraMountSpec& mount);

/// The scene's camera model at the mount's resolution.
nav::PinholeCamera CameraModel(const CameraMountSpec& mount);

}  // namespace fbn::sim
