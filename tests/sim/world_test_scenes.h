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

}  // namespace fbn::sim::test
