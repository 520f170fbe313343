#include "nav/view_quality.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace fbn::nav {

double NoiseSigmaGrey(const cv::Mat& image) {
  if (image.type() != CV_8UC1) throw std::invalid_argument("NoiseSigmaGrey: expected CV_8UC1");
  if (image.rows < 3 || image.cols < 3) return 0.0;
  double sum = 0.0;
  for (int y = 1; y + 1 < image.rows; ++y) {
    const std::uint8_t* a = image.ptr<std::uint8_t>(y - 1);
    const std::uint8_t* b = image.ptr<std::uint8_t>(y);
    const std::uint8_t* c = image.ptr<std::uint8_t>(y + 1);
    for (int x = 1; x + 1 < image.cols; ++x) {
      const int v = (a[x - 1] - 2 * a[x] + a[x + 1]) - 2 * (b[x - 1] - 2 * b[x] + b[x + 1]) +
                    (c[x - 1] - 2 * c[x] + c[x + 1]);
      sum += std::abs(v);
    }
  }
  const double n = 6.0 * (image.cols - 2) * (image.rows - 2);
  return std::sqrt(std::numbers::pi / 2.0) * sum / n;
}

std::string ViewQualityOptions::Problems() const {
  std::string p;
  if (!(smooth_sigma_px > 0.0) || !std::isfinite(smooth_sigma_px)) {
    p += "smooth_sigma_px must be finite and > 0, is " + std::to_string(smooth_sigma_px) + "\n";
  }
  if (detail_box_px < 3 || detail_box_px % 2 == 0) {
    p += "detail_box_px must be odd and >= 3, is " + std::to_string(detail_box_px) + "\n";
  }
  if (!(row_fraction >= 0.0 && row_fraction < 1.0)) {
    p += "row_fraction must lie in [0, 1), is " + std::to_string(row_fraction) + "\n";
  }
  return p;
}

ViewQuality MeasureViewQuality(const cv::Mat& image, const ViewQualityOptions& options) {
  if (const std::string p = options.Problems(); !p.empty()) {
    throw std::invalid_argument("MeasureViewQuality: " + p);
  }
  ViewQuality q;
  q.noise_grey = NoiseSigmaGrey(image);
  const int first_row = static_cast<int>(options.row_fraction * image.rows);
  const cv::Mat rows = image.rowRange(first_row, image.rows);
  cv::Mat grey, smooth, mean;
  rows.convertTo(grey, CV_32F);
  cv::GaussianBlur(grey, smooth, {0, 0}, options.smooth_sigma_px, 0.0, cv::BORDER_REFLECT);
  cv::blur(smooth, mean, {options.detail_box_px, options.detail_box_px}, {-1, -1},
           cv::BORDER_REFLECT);
  cv::Scalar m, s;
  cv::meanStdDev(smooth - mean, m, s);
  q.texture_grey = s[0];
  const double residual_noise_grey =
      q.noise_grey / (2.0 * std::sqrt(std::numbers::pi) * options.smooth_sigma_px);
  q.contrast_ratio = residual_noise_grey > 0.0 ? q.texture_grey / residual_noise_grey : 0.0;
  return q;
}

}  // namespace fbn::nav
