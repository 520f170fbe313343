#pragma once
/// @file
/// Grid maps in and out: Moving AI .map/.scen files and conductivity images.
///
/// Image convention: a single-channel (or colour, converted to grey) 8- or 16-bit image whose
/// grey level over its maximum (255 or 65535) is the conductivity ρ in [0, 1]: white conducts
/// (free floor), black insulates (obstacle), cells below kBlockedConductivity (grey < 128 of
/// 255) are obstacles. Moving AI .map (movingai.com/benchmarks/formats.html): '.', 'G' and 'S'
/// are passable (ρ = 1), every other character is blocked (ρ = 0). x is the column, y the row.

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "nav/planner.h"

namespace fbn::nav {

/// A loaded grid: `conductivity` (CV_64FC1) or, when the input is bad, `error` saying why.
struct GridMapLoad {
  std::optional<cv::Mat> conductivity;
  std::string error;
};

/// Parses the text of a Moving AI .map file.
GridMapLoad ParseMovingAiMap(const std::string& text);

/// Reads a .map file (by extension) or an image file.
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
