#pragma once
/// @file
/// Whether a view carries texture the flow can follow: the image's noise, estimated from the
/// image alone, against the contrast of its fine texture.
///
/// Noise (Immerkær, "Fast noise variance estimation", CVIU 1996): with the Laplacian-difference
/// mask N = [1 −2 1; −2 4 −2; 1 −2 1], which cancels any locally planar intensity,
///   σ_n = √(π/2) · Σ |I * N| / (6 (W − 2)(H − 2))   (grey levels).
/// Texture: the standard deviation σ_t of S − box(S), S = G_σs * I (the image smoothed at the
/// flow's scale, smooth_sigma_px), the box detail_box_px wide (the detail finer than it), over
/// the rows from row_fraction of the height down (the floor in front of the robot). Smoothing
/// leaves σ_n / (2√π σs) of the noise, so
///   contrast_ratio = σ_t · 2√π σs / σ_n:
/// about 1 for noise alone, large for texture the flow can follow.

#include <string>

#include <opencv2/core.hpp>

namespace fbn::nav {

struct ViewQuality {
  double noise_grey = 0.0;      ///< σ_n, grey levels
  double texture_grey = 0.0;    ///< σ_t, grey levels
  double contrast_ratio = 0.0;  ///< σ_t / σ_n (0 when σ_n is 0 and σ_t too)
};

struct ViewQualityOptions {
  double smooth_sigma_px = 2.0;  ///< σs of the smoothing, px (> 0)
  int detail_box_px = 31;        ///< the box whose mean is taken off, px (odd, >= 3)
  double row_fraction = 0.5;  ///< the measured rows: from this fraction of the height down

  /// Calls visit(key, field) for every field in declaration order (the settings file's keys).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("smooth_sigma_px", self.smooth_sigma_px);
    visit("detail_box_px", self.detail_box_px);
    visit("row_fraction", self.row_fraction);
  }
  /// One line per bad field ("key must ..., is v"), empty when valid.
  std::string Problems() const;
};

/// σ_n of an 8-bit single-channel image (Immerkær); 0 for an image under 3×3. Contract: type
/// CV_8UC1.
double NoiseSigmaGrey(const cv::Mat& image);

/// The view's noise, texture and their ratio. Contract: CV_8UC1 at least 3×3, options with an
/// odd box of 3 px or more and row_fraction in [0, 1).
ViewQuality MeasureViewQuality(const cv::Mat& image, const ViewQualityOptions& options = {});

}  // namespace fbn::nav
