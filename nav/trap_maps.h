#pragma once
/// @file
/// Generated test maps for planners: the traps of artificial potential fields (U-shapes,
/// concave pockets, spirals), narrow gaps, mazes, long corridors and maps whose goal cannot be
/// reached. All deterministic (seeded std::mt19937); conductivity 1 free, 0 blocked.

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "nav/planner.h"

namespace fbn::nav {

struct TrapMap {
  std::string name;
  cv::Mat conductivity;  ///< CV_64FC1
  GridCell start;
  GridCell goal;
  bool solvable = true;
  bool potential_field_trap = false;  ///< a local minimum of the classic potential lies en route
};

/// A perfect maze (recursive backtracker) of `cells_x` × `cells_y` corridor cells, each
/// `corridor_cells` wide with walls `wall_cells` thick; start top-left, goal bottom-right.
cv::Mat MakeMaze(int cells_x, int cells_y, int corridor_cells, int wall_cells, std::uint32_t seed);

/// The suite: at least 20 maps, about 64–160 cells a side.
std::vector<TrapMap> MakeTrapSuite();

/// Larger maps (mazes up to 511×511, long corridors) for the documentation tables.
std::vector<TrapMap> MakeLargeSuite();

}  // namespace fbn::nav
