#include "nav/flow_color.h"

#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace fbn::nav {
namespace {

// The Middlebury wheel's segment lengths: red–yellow, yellow–green, green–cyan, cyan–blue,
// blue–magenta, magenta–red.
constexpr std::array<int, 6> kSegments = {15, 6, 4, 11, 13, 6};

std::vector<cv::Vec3f> MakeWheel() {
  std::vector<cv::Vec3f> wheel;  // RGB in [0, 1]
  auto ramp = [&](int n, auto colour) {
    for (int i = 0; i < n; ++i) wheel.push_back(colour(static_cast<float>(i) / n));
  };
  ramp(kSegments[0], [](float t) { return cv::Vec3f(1, t, 0); });
  ramp(kSegments[1], [](float t) { return cv::Vec3f(1 - t, 1, 0); });
  ramp(kSegments[2], [](float t) { return cv::Vec3f(0, 1, t); });
  ramp(kSegments[3], [](float t) { return cv::Vec3f(0, 1 - t, 1); });
  ramp(kSegments[4], [](float t) { return cv::Vec3f(t, 0, 1); });
  ramp(kSegments[5], [](float t) { return cv::Vec3f(1, 0, 1 - t); });
  return wheel;
}

}  // namespace

cv::Mat FlowToColor(const cv::Mat& flow, double max_length_px) {
  if (flow.type() != CV_32FC2) throw std::invalid_argument("FlowToColor: flow must be CV_32FC2");
  static const std::vector<cv::Vec3f> wheel = MakeWheel();
  const int n = static_cast<int>(wheel.size());
  if (max_length_px <= 0.0) {
    for (int l = 0; l < flow.rows; ++l) {
      for (int k = 0; k < flow.cols; ++k) {
        const cv::Vec2f f = flow.at<cv::Vec2f>(l, k);
        if (std::isfinite(f[0]) && std::isfinite(f[1])) {
          max_length_px = std::max(max_length_px, std::hypot(double{f[0]}, double{f[1]}));
        }
      }
    }
    if (max_length_px <= 0.0) max_length_px = 1.0;
  }
  cv::Mat out(flow.size(), CV_8UC3, cv::Scalar::all(0));
  for (int l = 0; l < flow.rows; ++l) {
    for (int k = 0; k < flow.cols; ++k) {
      const cv::Vec2f f = flow.at<cv::Vec2f>(l, k);
      if (!std::isfinite(f[0]) || !std::isfinite(f[1])) continue;
      const double u = f[0] / max_length_px;
      const double v = f[1] / max_length_px;
      const double radius = std::min(1.0, std::hypot(u, v));
      const double angle = std::atan2(-v, -u) / M_PI;  // in [−1, 1]
      const double fk = (angle + 1.0) / 2.0 * (n - 1);
      const int k0 = static_cast<int>(std::floor(fk));
      const int k1 = (k0 + 1) % n;
      const double t = fk - k0;
      cv::Vec3b& px = out.at<cv::Vec3b>(l, k);
      for (int c = 0; c < 3; ++c) {
        const double col = (1.0 - t) * wheel[k0][c] + t * wheel[k1][c];
        const double shaded = 1.0 - radius * (1.0 - col);
        px[2 - c] = cv::saturate_cast<uchar>(255.0 * shaded);  // RGB → BGR
      }
    }
  }
  return out;
}

}  // namespace fbn::nav
