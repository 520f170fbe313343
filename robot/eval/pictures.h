#pragma once
/// @file
/// Pictures a person looks at: top-down maps with trajectories, contact sheets of frames,
/// colour-coded label images.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "robot/session/pictures.h"
#include "sim/occupancy_grid.h"
#include "sim/scene.h"

namespace fbn::robot {

/// A polyline in the world (x, y in metres) drawn in one colour (BGR).
struct Track {
  std::vector<Eigen::Vector2d> points_W;
  cv::Scalar colour_bgr;
  std::string label;
  int thickness_px = 2;
};

/// The room from above (+x right, +y up): free floor white, obstacles grey, the start (blue
/// circle of the robot's radius), the goal (a cross) and each track. `pixels_per_m` sets the scale.
cv::Mat DrawTopDown(const sim::Scene& scene, const sim::OccupancyGrid& grid,
                    const std::vector<Track>& tracks, double pixels_per_m);

/// A label image (CV_8UC1) in distinct colours: none black, floor grey, wall tan, each obstacle
/// its own hue.
cv::Mat ColourLabels(const cv::Mat& labels);

}  // namespace fbn::robot
