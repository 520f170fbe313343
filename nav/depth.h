#pragma once
/// @file
/// Stage 3 of the FBN pipeline, depth recovery by structure from motion (paper section 2.3,
/// eq. 2.4). With the motion X₂ = R·X₁ + T between the views and the flow u(p), a pixel's ray
/// p = K⁻¹(k, l, 1) and its match p′ = K⁻¹(k + u, l + v, 1) satisfy Z₂·p′ = Z·R·p + T, so
///
///     Z = ((T × p′) · (p′ × R p)) / ‖p′ × R p‖²                       (eq. 2.4)
///
/// the depth of the point in view 1 (Z along the optical axis, metres).
///
/// Ill-conditioned pixels are marked kInvalidDepth_m rather than given a number:
///   - unknown flow (NaN);
///   - too little parallax: the angle between p′ and R·p, times α_x (the parallax in pixels),
///     below min_parallax_px — this also covers pixels near the epipole, where any depth
///     gives almost the same flow;
///   - no texture: the smaller eigenvalue of the structure tensor of image 1 below
///     min_texture_eigenvalue (flow there comes from the smoothness term, not from the image);
///   - Z not positive or beyond max_depth_m.

#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "nav/calibration.h"

namespace fbn::nav {

struct DepthOptions {
  /// Least parallax for a depth, px: α_x·∠(p′, R·p). A 1 px parallax with 0.1 px flow error
  /// already means 10 % depth error.
  double min_parallax_px = 2.0;
  /// Least smaller eigenvalue of K_ρ * (∇I ∇Iᵀ) (intensities on 0…1, derivatives per px).
  double min_texture_eigenvalue = 1e-5;
  /// ρ of that structure tensor and σ of the pre-smoothing before its derivatives, px.
  double texture_window_sigma_px = 2.0;
  double texture_presmoothing_sigma_px = 0.8;
  /// Depths beyond this are not reported, metres.
  double max_depth_m = 20.0;

  /// Calls visit(key, field) for every field of `self` (an options object, const or not) in
  /// declaration order, the key being the field's name: the settings file's keys
  /// (robot/navigator/navigator_settings.h).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("min_parallax_px", self.min_parallax_px);
    visit("min_texture_eigenvalue", self.min_texture_eigenvalue);
    visit("texture_window_sigma_px", self.texture_window_sigma_px);
    visit("texture_presmoothing_sigma_px", self.texture_presmoothing_sigma_px);
    visit("max_depth_m", self.max_depth_m);
  }

  /// Every invalid field with its value, one per line; empty when usable.
  std::string Problems() const;
  /// Throws std::invalid_argument with Problems() unless it is empty.
  void Validate() const;
};

/// A depth map with the per-pixel confidence that travels with it.
struct DepthMap {
  cv::Mat depth_m;     ///< CV_32FC1, Z in metres; kInvalidDepth_m where ill-conditioned
  cv::Mat confidence;  ///< CV_32FC1, the smaller structure-tensor eigenvalue (0 where invalid)
};

/// The smaller eigenvalue of K_ρ * (∇I ∇Iᵀ) of a single-channel 8-bit or float (0…255) image,
/// per pixel, CV_32FC1. Threads: every filter runs over bands of rows (OpenCV's thread count), each
/// band reading the rows around it from the whole image, so any count gives the whole-image bytes.
/// With larger non-null it also receives the larger eigenvalue, half_trace + √(¼·(a − c)² + b²)
/// (CV_32FC1): small only where the image is uniform in every direction (a painted wall), where
/// the smaller one is small also on texture that runs one way (the floor's, at grazing angles).
cv::Mat TextureEigenvalue(const cv::Mat& image, double window_sigma_px,
                          double presmoothing_sigma_px, cv::Mat* larger = nullptr);

/// Eq. 2.4 for every pixel of flow (CV_32FC2, view 1 → view 2) with X_C2C1 the motion.
/// image1 (the flow's first image) gives the texture test. Throws std::invalid_argument on
/// sizes that differ from the camera's, wrong types or bad options.
DepthMap DepthFromFlow(const cv::Mat& flow, const cv::Mat& image1, const PinholeCamera& camera,
                       const Eigen::Isometry3d& X_C2C1, const DepthOptions& options = {});

/// The same with image 1's texture given: `texture` = TextureEigenvalue(image1,
/// options.texture_window_sigma_px, options.texture_presmoothing_sigma_px) (CV_32FC1 of the
/// camera's size), which does not depend on the flow or the motion, so a caller may compute it
/// beside them. It becomes the result's confidence: its data (shared with the caller's copies)
/// gets 0 on the invalid pixels. Throws std::invalid_argument on sizes or types other than those.
DepthMap DepthFromFlowAndTexture(const cv::Mat& flow, cv::Mat texture, const PinholeCamera& camera,
                                 const Eigen::Isometry3d& X_C2C1, const DepthOptions& options = {});

}  // namespace fbn::nav
