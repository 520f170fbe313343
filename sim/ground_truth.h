#pragma once
/// @file
/// Per-pair ground truth from rendered frames: exact optical flow from depth and the two camera
/// poses, the occlusion mask of the pair, warping by a flow, and the depth PNG encoding.
///
/// Flow follows nav/flow_io.h: CV_32FC2, (u, v) in pixels, u along columns k, v along rows l,
/// NaN in both components where unknown. Pixel coordinates follow nav::PinholeCamera (origin at
/// the centre of the top-left pixel). The scene is taken as rigid between the two views: pixels
/// of obstacles that moved between the frames get the flow of a static scene.

#include <filesystem>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "nav/calibration.h"

namespace fbn::sim {

/// Exact flow of view 1 → view 2. For each pixel (k, l) of view 1 with depth Z = depth1_m(l, k)
/// ≠ kInvalidDepth_m: X_C1 = Z·K⁻¹·(k, l, 1), X_C2 = X_WC2⁻¹·X_WC1·X_C1, and if X_C2.z > 0 the
/// flow is Project(X_C2) − (k, l); NaN otherwise (no return, or behind camera 2). The flow may
/// point outside the image (OcclusionMask marks those pixels).
cv::Mat FlowFromDepth(const cv::Mat& depth1_m, const nav::PinholeCamera& camera,
                      const Eigen::Isometry3d& X_WC1, const Eigen::Isometry3d& X_WC2);

/// The default relative tolerance of OcclusionMask on Z in view 2.
inline constexpr double kDefaultOcclusionRelTol = 0.01;

/// Mask value of pixels with no valid correspondence in view 2.
inline constexpr unsigned char kOccluded = 255;
inline constexpr unsigned char kVisible = 0;

/// CV_8UC1 mask over view 1: kOccluded where the pixel has no usable correspondence in view 2 —
/// its flow is NaN, it lands outside the interior [0, W−1] × [0, H−1] of image 2 (where
/// bilinear sampling needs all four neighbours), or it is hidden there; kVisible elsewhere.
/// Hidden: the predicted depth Z₂ of the point in view 2 differs from depth2_m at its projected
/// location by more than rel_tol·Z₂. depth2_m is sampled as bilinearly interpolated inverse depth
/// (exact for planes, whose 1/Z is affine in (k, l)); any of the four neighbours without a
/// return counts as hidden.
cv::Mat OcclusionMask(const cv::Mat& flow, const cv::Mat& depth1_m, const cv::Mat& depth2_m,
                      const nav::PinholeCamera& camera, const Eigen::Isometry3d& X_WC1,
                      const Eigen::Isometry3d& X_WC2, double rel_tol = kDefaultOcclusionRelTol);

/// Image 2 warped back into view 1 by the flow: out(l, k) = I2(l + v, k + u), bilinear
/// (cv::remap). CV_32FC1 (any single-channel input, values unscaled); NaN where the flow is NaN
/// or (k + u, l + v) lies outside [0, W−1] × [0, H−1] (the region OcclusionMask keeps).
cv::Mat WarpByFlow(const cv::Mat& image2, const cv::Mat& flow);

/// Largest depth a 16-bit millimetre PNG holds: 65.535 m.
inline constexpr double kMaxPngDepth_m = 65.535;

/// Metres (CV_32FC1) → millimetres (CV_16UC1), rounded; kInvalidDepth_m, non-finite values and
/// depths beyond kMaxPngDepth_m + ½ mm → 0 (no return).
cv::Mat DepthToMillimetres(const cv::Mat& depth_m);

/// Millimetres (CV_16UC1) → metres (CV_32FC1); 0 → kInvalidDepth_m.
cv::Mat DepthFromMillimetres(const cv::Mat& depth_mm);

/// Writes depth as a 16-bit millimetre PNG; throws std::runtime_error naming the path on failure.
void WriteDepthPng(const std::filesystem::path& path, const cv::Mat& depth_m);

/// Reads a 16-bit millimetre depth PNG into metres; throws std::runtime_error naming the path if
/// it is missing or not a 16-bit single-channel image.
cv::Mat ReadDepthPng(const std::filesystem::path& path);

}  // namespace fbn::sim
