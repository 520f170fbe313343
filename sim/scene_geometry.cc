#include "sim/scene_geometry.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace fbn::sim {
namespace {

/// Half extents (x, y) of a rectangular footprint in the obstacle's own frame (after yaw).
Eigen::Vector2d RectangleHalfExtents_m(const ObstacleSpec& obstacle) {
  if (obstacle.shape == ShapeType::kBox) return 0.5 * obstacle.size_m.head<2>();
  return Eigen::Vector2d(0.5 * obstacle.length_m, obstacle.radius_m);  // lying cylinder
}

bool IsRectangle(const ObstacleSpec& obstacle) {
  return obstacle.shape == ShapeType::kBox ||
         (obstacle.shape == ShapeType::kCylinder && obstacle.lying);
}

}  // namespace

double FootprintSignedDistance_m(const ObstacleSpec& obstacle, const Eigen::Vector2d& p_W) {
  const Eigen::Vector2d d_W = p_W - obstacle.position_W;
  if (!IsRectangle(obstacle)) return d_W.norm() - obstacle.radius_m;
  // Rectangle in its own frame O: p_O = R(−yaw)·(p_W − centre).
  const Eigen::Vector2d p_O = Eigen::Rotation2Dd(-obstacle.yaw_rad) * d_W;
  const Eigen::Vector2d q = p_O.cwiseAbs() - RectangleHalfExtents_m(obstacle);
  const double outside_m = q.cwiseMax(0.0).norm();
  const double inside_m = std::min(q.maxCoeff(), 0.0);
  return outside_m + inside_m;
}

double ObstacleHeight_m(const ObstacleSpec& obstacle) {
  switch (obstacle.shape) {
    case ShapeType::kBox:
      return obstacle.size_m.z();
    case ShapeType::kCylinder:
      return obstacle.lying ? 2.0 * obstacle.radius_m : obstacle.length_m;
    case ShapeType::kSphere:
      return 2.0 * obstacle.radius_m;
  }
  return 0.0;
}

AlignedBox2 FootprintBounds_W(const ObstacleSpec& obstacle) {
  Eigen::Vector2d half_W;
  if (IsRectangle(obstacle)) {
    const Eigen::Vector2d h = RectangleHalfExtents_m(obstacle);
    const double c = std::abs(std::cos(obstacle.yaw_rad));
    const double s = std::abs(std::sin(obstacle.yaw_rad));
    half_W = Eigen::Vector2d(c * h.x() + s * h.y(), s * h.x() + c * h.y());
  } else {
    half_W = Eigen::Vector2d::Constant(obstacle.radius_m);
  }
  return {obstacle.position_W - half_W, obstacle.position_W + half_W};
}

AlignedBox2 RoomBounds_W(const RoomSpec& room) {
  const Eigen::Vector2d half(0.5 * room.size_x_m, 0.5 * room.size_y_m);
  return {-half, half};
}

AlignedBox2 RoomInterior_W(const RoomSpec& room) {
  const double t = room.walls ? room.walls->thickness_m : 0.0;
  const Eigen::Vector2d half(0.5 * room.size_x_m - t, 0.5 * room.size_y_m - t);
  return {-half, half};
}

double Clearance_m(const Scene& scene, const Eigen::Vector2d& p_W) {
  const AlignedBox2 interior = RoomInterior_W(scene.room);
  double d = std::min({p_W.x() - interior.min_W.x(), interior.max_W.x() - p_W.x(),
                       p_W.y() - interior.min_W.y(), interior.max_W.y() - p_W.y()});
  for (const ObstacleSpec& o : scene.obstacles) d = std::min(d, FootprintSignedDistance_m(o, p_W));
  return d;
}

}  // namespace fbn::sim
