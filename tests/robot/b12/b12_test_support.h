#pragma once
/// @file
/// What the B12 tests share: the open floor they drive on, ground truth from the emulator's
/// world, and angle differences.

#include <cmath>
#include <numbers>

#include "robot/b12_emulator/b12_emulator.h"
#include "sim/scene.h"
#include "sim/world.h"

namespace fbn::test {

/// An empty 8 m × 8 m room, no odometry noise, the robot at (-1, 0.5) m facing 0.3 rad.
inline sim::Scene B12OpenFloor() {
  sim::Scene scene;
  scene.name = "b12_open_floor";
  scene.room.size_x_m = 8.0;
  scene.room.size_y_m = 8.0;
  scene.robot.start = {-1.0, 0.5, 0.3};
  scene.goal_W = {3.0, 0.0};
  scene.noise.odometry = {};
  return scene;
}

inline double AngleDiff(double a_rad, double b_rad) {
  return std::remainder(a_rad - b_rad, 2.0 * std::numbers::pi);
}

inline sim::Pose2 TruthOf(robot::B12Emulator& emulator) {
  sim::Pose2 pose;
  emulator.WithWorld([&](sim::World& w) { pose = w.ground_truth_pose(); });
  return pose;
}

}  // namespace fbn::test
