#include "sim/camera_mount.h"

#include <cmath>

namespace fbn::sim {

Eigen::Isometry3d CameraInRobot(const CameraMountSpec& mount) {
  const double c = std::cos(mount.tilt_rad);
  const double s = std::sin(mount.tilt_rad);
  Eigen::Matrix3d R_BC;
  R_BC.col(0) = Eigen::Vector3d(0.0, -1.0, 0.0);  // x_C: right
  R_BC.col(1) = Eigen::Vector3d(-s, 0.0, -c);     // y_C: down, pitched with the tilt
  R_BC.col(2) = Eigen::Vector3d(c, 0.0, -s);      // z_C: optical axis, tilted down
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  X_BC.linear() = R_BC;
  X_BC.translation() = Eigen::Vector3d(mount.forward_m, 0.0, mount.height_m);
  return X_BC;
}

Eigen::Isometry3d CameraInWorld(const Pose2& robot_pose_W, const CameraMountSpec& mount) {
  return RobotInWorld(robot_pose_W) * CameraInRobot(mount);
}

nav::PinholeCamera CameraModel(const CameraMountSpec& mount) {
  return nav::PinholeCamera::FromModelName(mount.model, mount.width_px, mount.height_px);
}

}  // namespace fbn::sim
