#pragma once
/// @file
/// Scenes built in code for the world tests and the physics benchmark (the YAML loader lives
/// in another branch).

#include <numbers>
#include <string>

#include <Eigen/Core>

#include "sim/scene.h"

namespace fbn::sim::test {

inline constexpr double kDegToRad = std::numbers::pi / 180.0;

/// A large floor without walls or obstacles; the robot at the given start pose.
inline Scene OpenFloorScene(const Pose2& start = {}) {
  Scene scene;
  scene.name = "open floor";
  scene.room.size_x_m = 20.0;
  scene.room.size_y_m = 20.0;
  scene.robot.start = start;
  return scene;
}

inline ObstacleSpec Box(int id, const Eigen::Vector2d& position_W, double yaw_rad,
                        const Eigen::Vector3d& size_m, double mass_kg = 0.0) {
  ObstacleSpec o;
  o.id = id;
  o.name = "box" + std::to_string(id);
  o.shape = ShapeType::kBox;
  o.position_W = position_W;
  o.yaw_rad = yaw_rad;
  o.size_m = size_m;
  o.mass_kg = mass_kg;
  return o;
}

inline ObstacleSpec Cylinder(int id, const Eigen::Vector2d& position_W, double yaw_rad,
                             double radius_m, double length_m, bool lying, double mass_kg = 0.0) {
  ObstacleSpec o;
  o.id = id;
  o.name = "cylinder" + std::to_string(id);
  o.shape = ShapeType::kCylinder;
  o.position_W = position_W;
  o.yaw_rad = yaw_rad;
  o.radius_m = radius_m;
  o.length_m = length_m;
  o.lying = lying;
  o.mass_kg = mass_kg;
  return o;
}

inline ObstacleSpec Sphere(int id, const Eigen::Vector2d& position_W, double radius_m,
                           double mass_kg = 0.0) {
  ObstacleSpec o;
  o.id = id;
  o.name = "sphere" + std::to_string(id);
  o.shape = ShapeType::kSphere;
  o.position_W = position_W;
  o.radius_m = radius_m;
  o.mass_kg = mass_kg;
  return o;
}

/// Start of the robot in PaperRoomScene() and the side of the square loop it can drive there
/// (counter-clockwise: translate, rotate 90°, four times) without touching anything.
inline constexpr Pose2 kPaperRoomStart{-2.5, -1.5, 0.0};
inline constexpr double kPaperRoomLoopSide_m = 1.2;

/// The paper's room, about 35 m²: 7 × 5 m with walls, ten obstacles in three groups (two of
/// them dynamic), the robot in the lower left corner.
inline Scene PaperRoomScene() {
  Scene scene;
  scene.name = "paper room";
  scene.room.size_x_m = 7.0;
  scene.room.size_y_m = 5.0;
  scene.room.walls = WallSpec{};
  scene.robot.start = kPaperRoomStart;
  scene.noise.seed = 42;
  scene.noise.odometry.translation_sigma_m = 0.01;
  scene.noise.odometry.rotation_sigma_rad = 0.01;
  int id = 0;
  // Group 1: three boxes up front on the left.
  scene.obstacles.push_back(Box(++id, {1.2, 1.2}, 0.0, {0.4, 0.4, 0.5}));
  scene.obstacles.push_back(Box(++id, {1.8, 1.5}, 0.5, {0.3, 0.6, 0.4}));
  scene.obstacles.push_back(Box(++id, {1.5, 0.6}, -0.3, {0.5, 0.3, 0.3}, 3.0));
  // Group 2: round things on the right.
  scene.obstacles.push_back(Cylinder(++id, {1.5, -1.2}, 0.0, 0.15, 0.6, false));
  scene.obstacles.push_back(Cylinder(++id, {2.2, -1.6}, 0.8, 0.1, 0.6, true));
  scene.obstacles.push_back(Sphere(++id, {0.9, -1.7}, 0.15, 1.0));
  scene.obstacles.push_back(Cylinder(++id, {2.5, -0.6}, 0.0, 0.2, 0.4, false));
  // Group 3: a cluster near the far left wall.
  scene.obstacles.push_back(Box(++id, {-1.0, 1.6}, 0.2, {0.6, 0.3, 0.4}));
  scene.obstacles.push_back(Box(++id, {-1.8, 1.3}, 0.0, {0.3, 0.3, 0.8}));
  scene.obstacles.push_back(Cylinder(++id, {-0.4, 1.2}, 0.0, 0.12, 0.5, false));
  scene.goal_W = Eigen::Vector2d(2.8, 0.0);
  return scene;
}

}  // namespace fbn::sim::test
