// sim::ScoreObstacleMap on hand-made label images, where every count follows from the layout:
// the band at label boundaries, the range, obstacles below the height limit and unknown pixels.
#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "sim/obstacle_score.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/scene_geometry.h"

namespace fbn::sim {
namespace {

constexpr int kW = 40, kH = 20;

Scene TwoObstacles() {
  Scene scene;
  ObstacleSpec box;
  box.id = 1;
  box.size_m = Eigen::Vector3d(0.3, 0.3, 0.3);
  ObstacleSpec marker;
  marker.id = 2;
  marker.size_m = Eigen::Vector3d(0.1, 0.1, 0.02);
  scene.obstacles = {box, marker};
  return scene;
}

/// Floor everywhere, the box in columns [10, 20), the marker in [30, 34); depth 2 m.
struct View {
  cv::Mat labels = cv::Mat(kH, kW, CV_8UC1, cv::Scalar(kLabelFloor));
  cv::Mat depth_m = cv::Mat(kH, kW, CV_32FC1, cv::Scalar(2.0f));
  View() {
    labels.colRange(10, 20).setTo(ObstacleLabel(1));
    labels.colRange(30, 34).setTo(ObstacleLabel(2));
  }
};

TEST(ScoreObstacleMap, ExactMapScoresOneAndLeavesTheBandOut) {
  const View v;
  cv::Mat map(kH, kW, CV_32FC1, cv::Scalar(0.0f));
  map.colRange(10, 20).setTo(1.0f);
  map.colRange(30, 34).setTo(1.0f);
  cv::Mat picture;
  const ObstacleScore s = ScoreObstacleMap(map, v.labels, v.depth_m, TwoObstacles(), {}, &picture);
  // Band 2: box columns 12..17 scored (6 × 20); floor columns 0..7, 22..27 and 36..39 (the
  // marker and its band left out): 18 × 20.
  EXPECT_EQ(s.true_positive, 6 * kH);
  EXPECT_EQ(s.false_positive, 0);
  EXPECT_EQ(s.false_negative, 0);
  EXPECT_EQ(s.true_negative, 18 * kH);
  EXPECT_DOUBLE_EQ(s.precision(), 1.0);
  EXPECT_DOUBLE_EQ(s.recall(), 1.0);
  ASSERT_EQ(picture.type(), CV_8UC3);
  EXPECT_EQ(picture.at<cv::Vec3b>(0, 14), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(picture.at<cv::Vec3b>(0, 10), cv::Vec3b(64, 64, 64));
}

TEST(ScoreObstacleMap, FalseAlarmsMissesAndUnknown) {
  const View v;
  cv::Mat map(kH, kW, CV_32FC1, cv::Scalar(0.0f));
  map.colRange(12, 16).setTo(1.0f);                            // 4 of 6 box columns
  map.col(16).setTo(std::numeric_limits<float>::quiet_NaN());  // unknown: a miss
  map.colRange(0, 3).setTo(1.0f);                              // false alarms
  map.col(3).setTo(std::numeric_limits<float>::quiet_NaN());   // unknown floor
  const ObstacleScore s = ScoreObstacleMap(map, v.labels, v.depth_m, TwoObstacles());
  EXPECT_EQ(s.true_positive, 4 * kH);
  EXPECT_EQ(s.false_negative, 2 * kH);
  EXPECT_EQ(s.unknown_obstacle, kH);
  EXPECT_EQ(s.false_positive, 3 * kH);
  EXPECT_EQ(s.unknown_floor, kH);
  EXPECT_EQ(s.true_negative, 15 * kH);
  EXPECT_DOUBLE_EQ(s.precision(), 4.0 / 7.0);
  EXPECT_DOUBLE_EQ(s.recall(), 4.0 / 6.0);
}

TEST(ScoreObstacleMap, EveryPixelWithNoBandAndNoHeightLimit) {
  const View v;
  const cv::Mat map(kH, kW, CV_32FC1, cv::Scalar(0.0f));
  const ObstacleScore s = ScoreObstacleMap(map, v.labels, v.depth_m, TwoObstacles(),
                                           {.band_px = 0, .min_obstacle_height_m = 0.0});
  EXPECT_EQ(s.false_negative, (10 + 4) * kH);
  EXPECT_EQ(s.true_negative, (kW - 14) * kH);
  EXPECT_TRUE(std::isnan(s.precision()));  // nothing detected
  EXPECT_DOUBLE_EQ(s.recall(), 0.0);
}

TEST(ScoreObstacleMap, PixelsBeyondTheRangeOrWithoutDepthAreNotScored) {
  View v;
  v.depth_m.rowRange(0, 10).setTo(3.5f);
  v.depth_m.row(10).setTo(0.0f);
  const cv::Mat map(kH, kW, CV_32FC1, cv::Scalar(1.0f));
  const ObstacleScore s =
      ScoreObstacleMap(map, v.labels, v.depth_m, TwoObstacles(), {.range_m = 3.0, .band_px = 0});
  EXPECT_EQ(s.true_positive + s.false_positive + s.false_negative + s.true_negative,
            static_cast<long>(kH - 11) * (kW - 4));
}

TEST(ScoreObstacleMap, RejectsMismatchedInputsAndUnknownLabels) {
  const View v;
  const cv::Mat map(kH, kW, CV_32FC1, cv::Scalar(0.0f));
  EXPECT_THROW(ScoreObstacleMap(map(cv::Rect(0, 0, 10, 10)), v.labels, v.depth_m, TwoObstacles()),
               std::invalid_argument);
  EXPECT_THROW(ScoreObstacleMap(map, v.depth_m, v.depth_m, TwoObstacles()), std::invalid_argument);
  Scene one = TwoObstacles();
  one.obstacles.pop_back();  // the marker's label is no obstacle of this scene
  EXPECT_THROW(ScoreObstacleMap(map, v.labels, v.depth_m, one), std::invalid_argument);
}

TEST(ObstacleHeight, OfEachShape) {
  ObstacleSpec o;
  o.size_m = Eigen::Vector3d(1.0, 2.0, 0.4);
  EXPECT_DOUBLE_EQ(ObstacleHeight_m(o), 0.4);
  o.shape = ShapeType::kCylinder;
  o.radius_m = 0.1;
  o.length_m = 0.5;
  EXPECT_DOUBLE_EQ(ObstacleHeight_m(o), 0.5);
  o.lying = true;
  EXPECT_DOUBLE_EQ(ObstacleHeight_m(o), 0.2);
  o.shape = ShapeType::kSphere;
  EXPECT_DOUBLE_EQ(ObstacleHeight_m(o), 0.2);
}

}  // namespace
}  // namespace fbn::sim
