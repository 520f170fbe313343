#pragma once
/// @file
/// The initial guess of flow (paper section 2.2): the flow the known floor plane (eq. 2.3) would
/// show under the odometry's motion. For each pixel p = K⁻¹(k, l, 1): Z from eq. 2.3,
/// X₁ = Z·p, X₂ = R·X₁ + T, flow = Project(X₂) − (k, l). For a pure sideways move the flow is
/// horizontal and ∝ 1/Z, as the paper says. Rays that miss the floor (above the horizon) or
/// meet it beyond max_depth_m get the flow of a point at infinity, K·R·p projected (pure
/// rotation; zero without rotation).

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "nav/floor_plane.h"

namespace fbn::nav {

/// Default depth beyond which the floor counts as at infinity for the prior, metres.
inline constexpr double kDefaultPriorMaxDepth_m = 20.0;

/// CV_32FC2 floor-prior flow of view 1 → view 2, with X_C2C1 the motion (X₂ = R·X₁ + T) and
/// floor the floor plane seen from camera 1. Pixels whose point lands behind camera 2 get NaN.
/// Threads: rows are split over OpenCV's threads (cv::parallel_for_), so any count gives the same
/// bytes.
cv::Mat FloorPriorFlow(const PinholeCamera& camera, const FloorPlane& floor,
                       const Eigen::Isometry3d& X_C2C1,
                       double max_depth_m = kDefaultPriorMaxDepth_m);

/// The same on the pixels where `where` (CV_8UC1 of the camera's size) is non-zero, NaN
/// elsewhere: each row is computed from its first to its last such pixel, with the same bytes
/// there as the whole image has.
cv::Mat FloorPriorFlow(const PinholeCamera& camera, const FloorPlane& floor,
                       const Eigen::Isometry3d& X_C2C1, double max_depth_m, const cv::Mat& where);

}  // namespace fbn::nav
