#include "sim/obstacle_score.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "nav/obstacle_map.h"
#include "sim/renderer.h"
#include "sim/scene_geometry.h"

namespace fbn::sim {

double ObstacleScore::precision() const {
  const long detected = true_positive + false_positive;
  return detected > 0 ? static_cast<double>(true_positive) / static_cast<double>(detected)
                      : std::nan("");
}

double ObstacleScore::recall() const {
  const long truth = true_positive + false_negative;
  return truth > 0 ? static_cast<double>(true_positive) / static_cast<double>(truth) : std::nan("");
}

ObstacleScore ScoreObstacleMap(const cv::Mat& map, const cv::Mat& labels, const cv::Mat& depth_m,
                               const Scene& scene, const ObstacleScoreOptions& options,
                               cv::Mat* picture) {
  if (map.type() != CV_32FC1 || labels.type() != CV_8UC1 || depth_m.type() != CV_32FC1 ||
      map.size() != labels.size() || map.size() != depth_m.size()) {
    throw std::invalid_argument(
        "ScoreObstacleMap: map and depth_m must be CV_32FC1 and labels CV_8UC1, all one size");
  }
  if (options.band_px < 0 || !(options.range_m > 0.0)) {
    throw std::invalid_argument("ScoreObstacleMap: band_px must be >= 0 and range_m > 0");
  }
  cv::Mat label_max, label_min;  // the band's test: empty for band_px 0
  if (options.band_px > 0) {
    const cv::Mat kernel = cv::Mat::ones(2 * options.band_px + 1, 2 * options.band_px + 1, CV_8U);
    cv::dilate(labels, label_max, kernel);
    cv::erode(labels, label_min, kernel);
  }
  // tall[label]: whether the obstacle of that label counts in the score.
  std::vector<char> known(256, 0), tall(256, 0);
  for (const ObstacleSpec& o : scene.obstacles) {
    if (o.id < 1 || o.id > kMaxLabelledObstacleId) continue;  // not labelled in the image
    const std::uint8_t label = ObstacleLabel(o.id);
    known[label] = 1;
    tall[label] = ObstacleHeight_m(o) >= options.min_obstacle_height_m;
  }
  if (picture != nullptr) *picture = cv::Mat(map.size(), CV_8UC3, cv::Scalar(64, 64, 64));
  ObstacleScore s;
  for (int l = 0; l < map.rows; ++l) {
    const float* z_row = depth_m.ptr<float>(l);
    const std::uint8_t* label_row = labels.ptr<std::uint8_t>(l);
    const float* map_row = map.ptr<float>(l);
    for (int k = 0; k < map.cols; ++k) {
      const float z = z_row[k];
      const std::uint8_t label = label_row[k];
      if (!(z > 0.0f) || z > options.range_m || label == kLabelNone) continue;
      if (label >= kLabelObstacle0 && !known[label]) {
        throw std::invalid_argument("ScoreObstacleMap: label " + std::to_string(label) + " at (" +
                                    std::to_string(k) + ", " + std::to_string(l) +
                                    ") is of no obstacle of the scene");
      }
      if (!label_max.empty() &&
          label_max.at<std::uint8_t>(l, k) != label_min.at<std::uint8_t>(l, k)) {
        continue;
      }
      if (label >= kLabelObstacle0 && !tall[label]) continue;
      const bool truth = label != kLabelFloor;
      const float v = map_row[k];
      const bool detected = v >= nav::kDefaultObstacleThreshold;  // false for NaN
      if (std::isnan(v)) ++(truth ? s.unknown_obstacle : s.unknown_floor);
      ++(truth ? (detected ? s.true_positive : s.false_negative)
               : (detected ? s.false_positive : s.true_negative));
      if (picture != nullptr) {
        picture->at<cv::Vec3b>(l, k) =
            truth ? (detected ? cv::Vec3b(255, 255, 255) : cv::Vec3b(255, 0, 0))
                  : (detected ? cv::Vec3b(0, 0, 255) : cv::Vec3b(0, 0, 0));
      }
    }
  }
  return s;
}

}  // namespace fbn::sim
