#include "sim/occupancy_grid.h"

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "sim/scene_geometry.h"

namespace fbn::sim {
namespace {

/// A room side this close to a whole number of cells counts as whole (no extra column).
constexpr double kWholeCellSlack = 1e-9;

int CellCount(double length_m, double resolution_m) {
  return std::max(1, static_cast<int>(std::ceil(length_m / resolution_m - kWholeCellSlack)));
}

}  // namespace

Eigen::Vector2i OccupancyGrid::CellOf(const Eigen::Vector2d& p_W) const {
  return {static_cast<int>(std::floor((p_W.x() - x_min_m) / resolution_m)),
          static_cast<int>(std::floor((y_max_m - p_W.y()) / resolution_m))};
}

bool OccupancyGrid::IsOccupied(const Eigen::Vector2i& cell) const {
  if (!Contains(cell)) std::abort();
  return occupied.at<unsigned char>(cell.y(), cell.x()) == kOccupied;
}

OccupancyGrid MakeOccupancyGrid(const Scene& scene, double resolution_m, double inflate_m) {
  if (!(std::isfinite(resolution_m) && resolution_m > 0.0)) {
    throw std::invalid_argument("MakeOccupancyGrid: resolution_m must be positive, got " +
                                std::to_string(resolution_m));
  }
  if (!(std::isfinite(inflate_m) && inflate_m >= 0.0)) {
    throw std::invalid_argument("MakeOccupancyGrid: inflate_m must be ≥ 0, got " +
                                std::to_string(inflate_m));
  }
  const AlignedBox2 room = RoomBounds_W(scene.room);
  OccupancyGrid grid;
  grid.resolution_m = resolution_m;
  grid.x_min_m = room.min_W.x();
  grid.y_max_m = room.max_W.y();
  grid.occupied = cv::Mat(CellCount(scene.room.size_y_m, resolution_m),
                          CellCount(scene.room.size_x_m, resolution_m), CV_8UC1,
                          cv::Scalar(OccupancyGrid::kFree));

  // Walls: the band between the room's edge and the free floor, grown inwards by inflate_m.
  if (scene.room.walls) {
    const AlignedBox2 interior = RoomInterior_W(scene.room);
    const Eigen::Vector2d lo = interior.min_W.array() + inflate_m;
    const Eigen::Vector2d hi = interior.max_W.array() - inflate_m;
    for (int row = 0; row < grid.rows(); ++row) {
      for (int col = 0; col < grid.cols(); ++col) {
        const Eigen::Vector2d c = grid.CellCentre_W(col, row);
        if ((c.array() < lo.array()).any() || (c.array() > hi.array()).any()) {
          grid.occupied.at<unsigned char>(row, col) = OccupancyGrid::kOccupied;
        }
      }
    }
  }

  // Obstacles: only the cells under each grown footprint's bounding box are tested.
  for (const ObstacleSpec& obstacle : scene.obstacles) {
    const AlignedBox2 bounds = FootprintBounds_W(obstacle);
    const Eigen::Vector2i first =
        grid.CellOf({bounds.min_W.x() - inflate_m, bounds.max_W.y() + inflate_m});
    const Eigen::Vector2i last =
        grid.CellOf({bounds.max_W.x() + inflate_m, bounds.min_W.y() - inflate_m});
    for (int row = std::max(0, first.y()); row <= std::min(grid.rows() - 1, last.y()); ++row) {
      for (int col = std::max(0, first.x()); col <= std::min(grid.cols() - 1, last.x()); ++col) {
        if (FootprintSignedDistance_m(obstacle, grid.CellCentre_W(col, row)) <= inflate_m) {
          grid.occupied.at<unsigned char>(row, col) = OccupancyGrid::kOccupied;
        }
      }
    }
  }
  return grid;
}

}  // namespace fbn::sim
