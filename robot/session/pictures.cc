#include "robot/session/pictures.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <opencv2/imgproc.hpp>

#include "nav/dynamic_field.h"
#include "nav/planner.h"

namespace fbn::robot {
namespace {

constexpr double kFontScale = 0.4;
// |J| below this fraction of the largest current is drawn as the darkest colour.
constexpr double kCurrentDynamicRange = 1e-3;

}  // namespace

cv::Mat ContactSheet(const std::vector<cv::Mat>& frames, const std::vector<std::string>& captions,
                     int columns) {
  if (frames.empty()) return {};
  const int w = frames[0].cols;
  const int h = frames[0].rows;
  const int n = static_cast<int>(frames.size());
  columns = std::clamp(columns, 1, n);
  const int rows = (n + columns - 1) / columns;
  cv::Mat sheet(rows * h, columns * w, CV_8UC3, cv::Scalar::all(40));
  for (int i = 0; i < n; ++i) {
    cv::Mat tile;
    if (frames[i].channels() == 1) {
      cv::cvtColor(frames[i], tile, cv::COLOR_GRAY2BGR);
    } else {
      tile = frames[i];
    }
    cv::Mat dst = sheet(cv::Rect((i % columns) * w, (i / columns) * h, w, h));
    cv::resize(tile, dst, dst.size());
    if (i < static_cast<int>(captions.size())) {
      cv::putText(dst, captions[i], cv::Point(5, 14), cv::FONT_HERSHEY_SIMPLEX, kFontScale,
                  cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
      cv::putText(dst, captions[i], cv::Point(5, 14), cv::FONT_HERSHEY_SIMPLEX, kFontScale,
                  cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
    }
  }
  return sheet;
}

cv::Mat CurrentFieldPicture(const cv::Mat& rho, nav::GridCell start, nav::GridCell goal) {
  const nav::DynamicField field = nav::SolveDynamicField(rho, start, goal);
  cv::Mat magnitude;
  cv::magnitude(field.current_x, field.current_y, magnitude);
  double max_j = 0.0;
  cv::minMaxLoc(magnitude, nullptr, &max_j);
  cv::Mat grey(rho.size(), CV_8UC1, cv::Scalar(0));
  if (max_j > 0.0) {
    const double floor_j = max_j * kCurrentDynamicRange;
    for (int y = 0; y < rho.rows; ++y) {
      for (int x = 0; x < rho.cols; ++x) {
        const double j = std::max(magnitude.at<double>(y, x), floor_j);
        grey.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(
            255.0 * std::log(j / floor_j) / std::log(max_j / floor_j));
      }
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_INFERNO);
  for (int y = 0; y < rho.rows; ++y) {
    for (int x = 0; x < rho.cols; ++x) {
      if (!nav::IsConducting(rho, {x, y}))
        colour.at<cv::Vec3b>(y, x) = cv::Vec3b(0, 0, 0);
      else if (!field.in_field.at<std::uint8_t>(y, x)) {
        colour.at<cv::Vec3b>(y, x) = cv::Vec3b(96, 96, 96);
      }
    }
  }
  return colour;
}

cv::Mat NeedleMap(const cv::Mat& image, const cv::Mat& flow, int step_px, double scale) {
  CV_Assert(image.type() == CV_8UC1 && flow.type() == CV_32FC2 && image.size() == flow.size());
  cv::Mat out;
  cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  for (int y = step_px / 2; y < flow.rows; y += step_px) {
    for (int x = step_px / 2; x < flow.cols; x += step_px) {
      const cv::Vec2f f = flow.at<cv::Vec2f>(y, x);
      if (!std::isfinite(f[0]) || !std::isfinite(f[1])) continue;
      const cv::Point2d from(x, y);
      const cv::Point2d to(x + scale * f[0], y + scale * f[1]);
      cv::arrowedLine(out, from, to, cv::Scalar(0, 220, 255), 1, cv::LINE_AA, 0, 0.3);
    }
  }
  return out;
}

cv::Mat DepthPicture(const cv::Mat& depth_m, double max_depth_m) {
  CV_Assert(depth_m.type() == CV_32FC1 && max_depth_m > 0.0);
  cv::Mat grey(depth_m.size(), CV_8UC1);
  for (int y = 0; y < depth_m.rows; ++y) {
    for (int x = 0; x < depth_m.cols; ++x) {
      grey.at<std::uint8_t>(y, x) =
          cv::saturate_cast<std::uint8_t>(255.0 * depth_m.at<float>(y, x) / max_depth_m);
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), depth_m <= 0.0f);
  return colour;
}

cv::Mat ObstaclePicture(const cv::Mat& obstacle_map) {
  CV_Assert(obstacle_map.type() == CV_32FC1);
  cv::Mat out(obstacle_map.size(), CV_8UC3);
  for (int y = 0; y < out.rows; ++y) {
    for (int x = 0; x < out.cols; ++x) {
      const float o = obstacle_map.at<float>(y, x);
      const auto v = cv::saturate_cast<std::uint8_t>(255.0 * (1.0 - o));
      out.at<cv::Vec3b>(y, x) = std::isfinite(o) ? cv::Vec3b(v, v, v) : cv::Vec3b(160, 90, 40);
    }
  }
  return out;
}

}  // namespace fbn::robot
