#pragma once
/// @file
/// A planar pose: the robot's position on the floor and its heading.

namespace fbn::nav {

/// Pose of the robot frame B in the world W, projected on the floor: position in metres, yaw in
/// radians, counter-clockwise from +x (REP-103).
struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

}  // namespace fbn::nav
