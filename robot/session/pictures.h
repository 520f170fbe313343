#pragma once
/// @file
/// Pictures of what the navigator saw and decided, from its records alone (no ground truth): the
/// flow as needles, depth, obstacle maps, the dynamic field, contact sheets.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "nav/planner.h"

namespace fbn::robot {

/// Frames (CV_8UC1 or CV_8UC3) tiled left to right, top to bottom, `columns` wide, each with its
/// caption written in its top-left corner.
cv::Mat ContactSheet(const std::vector<cv::Mat>& frames, const std::vector<std::string>& captions,
                     int columns);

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
