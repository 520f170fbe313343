// The three obstacle stages end to end on rendered scenes (depth → basic map → enlargement →
// RCM): the RCM the planners get insulates every scored obstacle pixel, conducts at the source
// (the bottom middle of the image, section 2.5) and on the floor well clear of obstacles, and
// stays in (0, 1]. From ground-truth and from estimated depth.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/obstacle_enlargement.h"
#include "nav/obstacle_map.h"
#include "nav/planner.h"
#include "nav/rcm.h"
#include "obstacle_test_pairs.h"
#include "sim/renderer.h"

namespace fbn::sim {
namespace {

using test::ObstaclePair;

constexpr double kRange_m = 3.0;
/// Obstacle pixels (labels ≥ kLabelObstacle0, within kRange_m) that must insulate.
constexpr double kMinInsulatingFraction = 0.95;
/// Floor pixels this far (px) from any non-floor label must conduct, at least this fraction.
constexpr int kClearOfObstacles_px = 40;
constexpr double kMinConductingClearFloorFraction = 0.95;

struct Pipeline {
  cv::Mat rcm;
  double tau = 0.0;
  double basic_ms = 0.0, enlarge_ms = 0.0, rcm_ms = 0.0;
};

Pipeline RunStages(const ObstaclePair& pair, const cv::Mat& depth_m,
                   const nav::ObstacleMapOptions& options) {
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  Pipeline p;
  const auto t0 = Clock::now();
  const cv::Mat basic = nav::BasicObstacleMap(depth_m, pair.camera, pair.floor(), options);
  const auto t1 = Clock::now();
  const cv::Mat enlarged =
      nav::EnlargeObstacles(basic, pair.camera, pair.floor(), pair.scene.robot.radius_m);
  const auto t2 = Clock::now();
  p.rcm = nav::RelativeConductivityMap(enlarged);
  const auto t3 = Clock::now();
  p.tau = nav::RcmThreshold(enlarged);
  p.basic_ms = ms(t0, t1);
  p.enlarge_ms = ms(t1, t2);
  p.rcm_ms = ms(t2, t3);
  return p;
}

void ExpectUsableRcm(const Pipeline& p, const ObstaclePair& pair, const std::string& what) {
  ASSERT_EQ(p.rcm.type(), CV_64FC1);
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(p.rcm, &lo, &hi);
  EXPECT_GT(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  const cv::Mat not_floor = pair.before.labels != kLabelFloor;
  cv::Mat distance_px;
  cv::distanceTransform(~not_floor, distance_px, cv::DIST_L2, 3);
  long obstacle = 0, insulating = 0, clear = 0, conducting = 0;
  for (int l = 0; l < p.rcm.rows; ++l) {
    for (int k = 0; k < p.rcm.cols; ++k) {
      const float z = pair.before.depth_m.at<float>(l, k);
      if (z == nav::kInvalidDepth_m || z > kRange_m) continue;
      const bool blocked = p.rcm.at<double>(l, k) < nav::kBlockedConductivity;
      if (pair.before.labels.at<unsigned char>(l, k) >= kLabelObstacle0) {
        ++obstacle;
        insulating += blocked;
      } else if (pair.before.labels.at<unsigned char>(l, k) == kLabelFloor &&
                 distance_px.at<float>(l, k) > kClearOfObstacles_px) {
        ++clear;
        conducting += !blocked;
      }
    }
  }
  ASSERT_GT(obstacle, 0);
  ASSERT_GT(clear, 0);
  const double insulating_fraction = static_cast<double>(insulating) / obstacle;
  const double conducting_fraction = static_cast<double>(conducting) / clear;
  std::printf(
      "%-28s tau %.2f; obstacles insulating %.4f, clear floor conducting %.4f; basic %.1f ms, "
      "enlarge %.1f ms, RCM %.1f ms\n",
      what.c_str(), p.tau, insulating_fraction, conducting_fraction, p.basic_ms, p.enlarge_ms,
      p.rcm_ms);
  EXPECT_GE(insulating_fraction, kMinInsulatingFraction);
  EXPECT_GE(conducting_fraction, kMinConductingClearFloorFraction);
  const nav::GridCell source{p.rcm.cols / 2, p.rcm.rows - 1};
  EXPECT_TRUE(nav::IsConducting(p.rcm, source)) << "the source cell is blocked";
}

class RcmOnScene : public ::testing::TestWithParam<std::string> {};

TEST_P(RcmOnScene, FromGroundTruthAndEstimatedDepth) {
  const ObstaclePair pair = test::RenderSidewaysPair(test::LibraryScene(GetParam()));
  ExpectUsableRcm(RunStages(pair, pair.before.depth_m, nav::ObstacleMapOptions::ForExactDepth()),
                  pair, GetParam() + ", GT depth:");
  ExpectUsableRcm(RunStages(pair, pair.estimated.depth_m, {}), pair,
                  GetParam() + ", estimated depth:");
}

INSTANTIATE_TEST_SUITE_P(Scenes, RcmOnScene,
                         ::testing::Values("paper_room", "single_box", "clutter"));

}  // namespace
}  // namespace fbn::sim
