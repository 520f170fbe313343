#pragma once
/// @file
/// A planar pose: the robot's position on the floor and its heading.

#include <cmath>

#include <Eigen/Geometry>

namespace fbn::nav {

/// Pose of the robot frame B in the world W, projected on the floor: position in metres, yaw in
/// radians, counter-clockwise from +x (REP-103).
struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

/// An angle wrapped to (−π, π], radians.
inline double WrapAngle(double angle_rad) {
  const double a = std::remainder(angle_rad, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

/// X_WB for a planar pose: translation (x, y, 0), rotation yaw about z.
inline Eigen::Isometry3d RobotInWorld(const Pose2& pose_W) {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = Eigen::Vector3d(pose_W.x_m, pose_W.y_m, 0.0);
  X_WB.linear() = Eigen::AngleAxisd(pose_W.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X_WB;
}

/// p_W = R(yaw)·p_F + t for a point p_F given in the frame F whose pose in W is frame_W.
inline Eigen::Vector2d PointToWorld(const Pose2& frame_W, const Eigen::Vector2d& p_F) {
  const double c = std::cos(frame_W.yaw_rad), s = std::sin(frame_W.yaw_rad);
  return {frame_W.x_m + c * p_F.x() - s * p_F.y(), frame_W.y_m + s * p_F.x() + c * p_F.y()};
}

/// The pose pose_W expressed in the frame F whose pose in W is frame_W: position
/// R(yaw_F)ᵀ·(p_W − t_F), heading yaw − yaw_F wrapped to (−π, π].
inline Pose2 PoseInFrame(const Pose2& frame_W, const Pose2& pose_W) {
  const double c = std::cos(frame_W.yaw_rad), s = std::sin(frame_W.yaw_rad);
  const double dx = pose_W.x_m - frame_W.x_m, dy = pose_W.y_m - frame_W.y_m;
  return {c * dx + s * dy, -s * dx + c * dy, WrapAngle(pose_W.yaw_rad - frame_W.yaw_rad)};
}

/// The pose pose_F, given in the frame F whose pose in W is frame_W, expressed in W: position
/// R(yaw_F)·p_F + t_F, heading yaw_F + yaw (not wrapped). PoseInFrame's inverse.
inline Pose2 PoseToWorld(const Pose2& frame_W, const Pose2& pose_F) {
  const Eigen::Vector2d p_W = PointToWorld(frame_W, {pose_F.x_m, pose_F.y_m});
  return {p_W.x(), p_W.y(), frame_W.yaw_rad + pose_F.yaw_rad};
}

}  // namespace fbn::nav
