#pragma once
/// @file
/// Pictures a person looks at: top-down maps with trajectories, contact sheets of frames,
/// colour-coded label images.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "nav/planner.h"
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

/// Frames (CV_8UC1 or CV_8UC3) tiled left to right, top to bottom, `columns` wide, each with its
/// caption written in its top-left corner.
cv::Mat ContactSheet(const std::vector<cv::Mat>& frames, const std::vector<std::string>& captions,
                     int columns);

/// A label image (CV_8UC1) in distinct colours: none black, floor grey, wall tan, each obstacle
/// its own hue.
cv::Mat ColourLabels(const cv::Mat& labels);

/// The dynamic field's current magnitude |J| on a conductivity grid, log scale over three decades
/// (inferno colours); obstacles black, conducting cells outside the source's region grey.
cv::Mat CurrentFieldPicture(const cv::Mat& conductivity, nav::GridCell source, nav::GridCell drain);

/// The flow as a needle map: every step_px-th pixel's flow drawn as an arrow (length × scale)
/// on the image (CV_8UC1), BGR.
cv::Mat NeedleMap(const cv::Mat& image, const cv::Mat& flow, int step_px, double scale);

/// Depth (CV_32FC1 metres, 0 = invalid) in turbo colours from 0 to max_depth_m; invalid black.
cv::Mat DepthPicture(const cv::Mat& depth_m, double max_depth_m);

/// An obstacle map (CV_32FC1 in [0, 1], NaN unknown): free white, obstacle black, unknown blue.
cv::Mat ObstaclePicture(const cv::Mat& obstacle_map);

}  // namespace fbn::robot
