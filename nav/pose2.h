#pragma once
/// @file
/// A planar pose: the robot's position on the floor and its heading.

#include <Eigen/Geometry>

namespace fbn::nav {

/// Pose of the robot frame B in the world W, projected on the floor: position in metres, yaw in
/// radians, counter-clockwise from +x (REP-103).
struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

/// X_WB for a planar pose: translation (x, y, 0), rotation yaw about z.
inline Eigen::Isometry3d RobotInWorld(const Pose2& pose_W) {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = Eigen::Vector3d(pose_W.x_m, pose_W.y_m, 0.0);
  X_WB.linear() = Eigen::AngleAxisd(pose_W.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X_WB;
}

}  // namespace fbn::nav
