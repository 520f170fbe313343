#pragma once
/// @file
/// Grid maps in and out: Moving AI .map/.scen files and conductivity images.
///
/// Image convention: a single-channel (or colour, converted to grey) 8- or 16-bit image whose
/// grey level over its maximum (255 or 65535) is the conductivity ρ in [0, 1]: white conducts
/// (free floor), black insulates (obstacle), cells below kBlockedConductivity (grey < 128 of
/// 255) are obstacles. Moving AI .map (movingai.com/benchmarks/formats.html): '.', 'G' and 'S'
/// are passable (ρ = 1), every other character is blocked (ρ = 0). x is the column, y the row.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "nav/planner.h"

namespace fbn::nav {

/// Largest grid a map file may hold, in cells (a .map's width × height, an image's pixels):
/// 2^22, e.g. 2048 × 2048. Measured with fbn plan on 2048 × 2048 maps (open, and 10 % random
/// obstacles): the dynamic field (df) peaks at 2.1 GB resident in 3.4 s (open) to 7.0 s
/// (random), about 470 bytes a cell; harmonic 0.94 GB, 1.6 s; potential and A* under 0.2 GB.
/// 4096 × 4096 would take df to about 8 GB and half a minute (extrapolated). The Moving AI city
/// maps (1024 × 1024) fit four times over.
inline constexpr std::int64_t kMaxGridCells = std::int64_t{1} << 22;
/// Longest side of a grid map, in cells.
inline constexpr int kMaxGridSideCells = 1 << 14;
/// Largest .map file: a full-size map (kMaxGridCells characters plus a CR LF per row of at most
/// kMaxGridSideCells rows) fits in under half of it.
inline constexpr std::uintmax_t kMaxMapFileBytes = std::uintmax_t{8} << 20;

/// A loaded grid: `conductivity` (CV_64FC1) or, when the input is bad, `error` saying why.
struct GridMapLoad {
  std::optional<cv::Mat> conductivity;
  std::string error;
};

/// Parses the text of a Moving AI .map file: "type T", then "height H" and "width W" (either
/// order, each once), "map", then H rows of W characters. The size is checked against
/// kMaxGridSideCells and kMaxGridCells before the grid is allocated. Errors name the line: "line 3:
/// \"height\" given twice (first on line 2)".
GridMapLoad ParseMovingAiMap(const std::string& text);

/// Reads a .map file (by extension; at most kMaxMapFileBytes) or an image file (an accepted
/// format of nav/input_file.h, at most kMaxGridCells pixels, checked from its header before it
/// is decoded). Errors start with the path; a path that is not a regular file is refused with
/// what it is (a folder, a FIFO, a device, ...).
GridMapLoad LoadGridMap(const std::string& path);

/// One problem of a Moving AI .scen file.
struct ScenarioProblem {
  int bucket = 0;
  std::string map;
  int map_width = 0;
  int map_height = 0;
  GridCell start;
  GridCell goal;
  double optimal_length_cells = 0.0;  ///< octile, no corner cutting
};

/// Parses the text of a .scen file ("version 1" then 9 fields a line); nullopt and `error` set
/// on bad input.
std::optional<std::vector<ScenarioProblem>> ParseScenario(const std::string& text,
                                                          std::string* error);

/// The grid as an 8-bit picture: white free, black blocked, grey levels for conductivity.
cv::Mat ConductivityToImage(const cv::Mat& conductivity);

}  // namespace fbn::nav
