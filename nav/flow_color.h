#pragma once
/// @file
/// Flow fields as pictures: the Middlebury colour code (hue = direction, saturation = length).

#include <opencv2/core.hpp>

namespace fbn::nav {

/// CV_8UC3 (BGR) picture of a CV_32FC2 flow field in the Middlebury colour code (Baker et al.,
/// IJCV 2011). Lengths are scaled by max_length_px (≤ 0: the largest finite length in the field);
/// a length at or above it is fully saturated. Unknown (NaN) pixels are black.
cv::Mat FlowToColor(const cv::Mat& flow, double max_length_px = 0.0);

}  // namespace fbn::nav
