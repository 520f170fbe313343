#pragma once
/// @file
/// Scenes and obstacles built in code for the sim tests (scenes/*.yaml are for users; these
/// keep each test's geometry next to its assertions).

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

/// A paper-like room: 7 × 5 m, walls, carpet, three groups of boxes, cylinders and spheres in
/// front of a robot at (−2.5, 0) facing +x; WAT-902A 320×240 at 0.5 m, tilted 30°, 0.1 m ahead.
inline Scene PaperRoom() {
  Scene scene;
  scene.name = "paper_room (test)";
  scene.room.size_x_m = 7.0;
  scene.room.size_y_m = 5.0;
  scene.room.floor.texture = FloorTexture::kCarpet;
  scene.room.floor.seed = 7;
  scene.room.walls = WallSpec{};
  LightSpec ambient;
  ambient.type = LightType::kAmbient;
  ambient.intensity = 0.45;
  LightSpec sun;
  sun.type = LightType::kDirectional;
  sun.intensity = 0.45;
  sun.direction_W = Eigen::Vector3d(0.3, 0.2, -1.0);
  LightSpec lamp;
  lamp.type = LightType::kPoint;
  lamp.intensity = 1.2;
  lamp.position_W = Eigen::Vector3d(0.0, 0.0, 2.5);
  scene.lights = {ambient, sun, lamp};
  // Group 1, near: a box and an upright cylinder.
  scene.obstacles.push_back(Box(1, {-1.3, 0.35}, 0.3, {0.30, 0.30, 0.40}));
  scene.obstacles.push_back(Cylinder(2, {-1.1, -0.45}, 0.0, 0.12, 0.5, false));
  // Group 2, middle: a sphere, a checkered box, a lying cylinder.
  scene.obstacles.push_back(Sphere(3, {-0.2, 0.7}, 0.15));
  scene.obstacles.push_back(Box(4, {0.1, -0.3}, -0.4, {0.4, 0.25, 0.3}));
  scene.obstacles.push_back(Cylinder(5, {0.0, -1.2}, 0.8, 0.1, 0.6, true));
  // Group 3, far: a tall box, a sphere and a cylinder.
  scene.obstacles.push_back(Box(6, {1.6, 0.9}, 0.0, {0.5, 0.5, 0.8}));
  scene.obstacles.push_back(Sphere(7, {1.3, -0.6}, 0.25));
  scene.obstacles.push_back(Cylinder(8, {2.0, -0.1}, 0.0, 0.2, 0.9, false));
  scene.obstacles[3].pattern = SurfacePattern::kChecker;
  for (ObstacleSpec& o : scene.obstacles) o.intensity = 0.7;
  scene.robot.start = Pose2{-2.5, 0.0, 0.0};
  scene.camera.model = "WAT-902A";
  scene.camera.width_px = 320;
  scene.camera.height_px = 240;
  scene.camera.height_m = 0.5;
  scene.camera.tilt_rad = 30.0 * std::numbers::pi / 180.0;
  scene.camera.forward_m = 0.1;
  scene.goal_W = {2.5, 0.0};
  scene.noise.seed = 11;
  scene.noise.image_sigma = 2.0;
  return scene;
}

}  // namespace fbn::sim::test
