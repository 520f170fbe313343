#pragma once
/// @file
/// The top-down occupancy grid of a scene: ground truth for planners (DESIGN.md, "Ground truth
/// the simulator owns").
///
/// The grid covers the room, walls included. Cell (col, row) covers world x ∈ [x_min_m +
/// col·res, x_min_m + (col+1)·res) and y ∈ (y_max_m − (row+1)·res, y_max_m − row·res]: row 0 lies
/// at the room's +y edge, so the image shows the room seen from above with +x right and +y up.
/// When the room's size is not a whole number of cells the last column and row reach past its
/// +x and −y edges.

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "sim/scene.h"

namespace fbn::sim {

struct OccupancyGrid {
  static constexpr unsigned char kFree = 0;
  static constexpr unsigned char kOccupied = 255;

  cv::Mat occupied;           ///< CV_8UC1, rows × cols, kOccupied or kFree
  double resolution_m = 0.0;  ///< cell edge
  double x_min_m = 0.0;       ///< W x of the grid's left edge (column 0)
  double y_max_m = 0.0;       ///< W y of the grid's top edge (row 0)

  int cols() const { return occupied.cols; }
  int rows() const { return occupied.rows; }

  /// The W position of a cell's centre.
  Eigen::Vector2d CellCentre_W(int col, int row) const {
    return {x_min_m + (col + 0.5) * resolution_m, y_max_m - (row + 0.5) * resolution_m};
  }

  /// The (col, row) of the cell holding p_W; may lie outside the grid (check with Contains).
  Eigen::Vector2i CellOf(const Eigen::Vector2d& p_W) const;

  /// True when (col, row) is a cell of the grid.
  bool Contains(const Eigen::Vector2i& cell) const {
    return cell.x() >= 0 && cell.y() >= 0 && cell.x() < cols() && cell.y() < rows();
  }

  /// True when the cell is occupied. Precondition: Contains(cell) (aborts otherwise).
  bool IsOccupied(const Eigen::Vector2i& cell) const;
};

/// Rasterises the obstacles' footprints (sim/scene_geometry.h: yawed box rectangle, upright
/// cylinder disc, lying cylinder rectangle, sphere disc) and the walls' bands. A cell is
/// occupied when its centre lies inside a footprint or wall grown by inflate_m, i.e. within
/// inflate_m of it (a Minkowski sum with a disc, so grown boxes get rounded corners). With
/// inflate_m = the robot's radius this is the configuration space of the robot's centre. An open
/// floor (no walls) marks nothing at the room's edge.
///
/// Throws std::invalid_argument unless resolution_m > 0 and inflate_m ≥ 0 (both finite).
OccupancyGrid MakeOccupancyGrid(const Scene& scene, double resolution_m, double inflate_m = 0.0);

}  // namespace fbn::sim
