#include "robot/eval/pictures.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <opencv2/imgproc.hpp>

#include "nav/dynamic_field.h"
#include "nav/planner.h"

namespace fbn::robot {
namespace {

const cv::Scalar kFreeColour(255, 255, 255);
const cv::Scalar kObstacleColour(110, 110, 110);
const cv::Scalar kStartColour(200, 120, 0);
const cv::Scalar kGoalColour(0, 140, 255);

}  // namespace

cv::Mat DrawTopDown(const sim::Scene& scene, const sim::OccupancyGrid& grid,
                    const std::vector<Track>& tracks, double pixels_per_m) {
  const double scale = pixels_per_m * grid.resolution_m;  // image pixels per grid cell
  cv::Mat occupied;
  cv::resize(grid.occupied, occupied, cv::Size(), scale, scale, cv::INTER_NEAREST);
  cv::Mat out(occupied.size(), CV_8UC3, kFreeColour);
  out.setTo(kObstacleColour, occupied);
  auto to_px = [&](const Eigen::Vector2d& p_W) {
    return cv::Point2d((p_W.x() - grid.x_min_m) * pixels_per_m,
                       (grid.y_max_m - p_W.y()) * pixels_per_m);
  };
  const int shift = 4;  // sub-pixel drawing
  auto fix = [&](const cv::Point2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x * (1 << shift))),
                     static_cast<int>(std::lround(p.y * (1 << shift))));
  };
  const Eigen::Vector2d start(scene.robot.start.x_m, scene.robot.start.y_m);
  const int radius_px =
      static_cast<int>(std::lround(scene.robot.radius_m * pixels_per_m * (1 << shift)));
  cv::circle(out, fix(to_px(start)), radius_px, kStartColour, 2, cv::LINE_AA, shift);
  const Eigen::Vector2d heading(std::cos(scene.robot.start.yaw_rad),
                                std::sin(scene.robot.start.yaw_rad));
  cv::line(out, fix(to_px(start)), fix(to_px(start + scene.robot.radius_m * heading)), kStartColour,
           2, cv::LINE_AA, shift);
  const cv::Point2d goal = to_px(scene.goal_W);
  const double arm = 0.12 * pixels_per_m;
  cv::line(out, fix(goal + cv::Point2d(-arm, -arm)), fix(goal + cv::Point2d(arm, arm)), kGoalColour,
           3, cv::LINE_AA, shift);
  cv::line(out, fix(goal + cv::Point2d(-arm, arm)), fix(goal + cv::Point2d(arm, -arm)), kGoalColour,
           3, cv::LINE_AA, shift);
  int legend_y = 16;
  for (const Track& track : tracks) {
    for (size_t i = 1; i < track.points_W.size(); ++i) {
      cv::line(out, fix(to_px(track.points_W[i - 1])), fix(to_px(track.points_W[i])),
               track.colour_bgr, track.thickness_px, cv::LINE_AA, shift);
    }
    if (!track.label.empty()) {
      cv::putText(out, track.label, cv::Point(8, legend_y), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  track.colour_bgr, 1, cv::LINE_AA);
      legend_y += 18;
    }
  }
  return out;
}

cv::Mat ColourLabels(const cv::Mat& labels) {
  CV_Assert(labels.type() == CV_8UC1);
  cv::Mat lut(1, 256, CV_8UC3);
  lut.at<cv::Vec3b>(0) = cv::Vec3b(0, 0, 0);
  lut.at<cv::Vec3b>(1) = cv::Vec3b(150, 150, 150);
  lut.at<cv::Vec3b>(2) = cv::Vec3b(120, 170, 210);
  for (int v = 3; v < 256; ++v) {
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar((v * 47) % 180, 220, 255));
    cv::Mat bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    lut.at<cv::Vec3b>(v) = bgr.at<cv::Vec3b>(0);
  }
  cv::Mat in3;
  cv::cvtColor(labels, in3, cv::COLOR_GRAY2BGR);
  cv::Mat out;
  cv::LUT(in3, lut, out);
  return out;
}

}  // namespace fbn::robot
