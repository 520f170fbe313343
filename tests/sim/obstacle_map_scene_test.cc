// The basic obstacle map (paper section 2.4) on rendered scenes against the renderer's label
// image, from ground-truth depth and from depth estimated by our flow (the paper's 5 cm sideways
// pair, eq. 2.4). docs/obstacles.md defines the scores and records the figures.
//
// Score (sim/obstacle_score.h; fbn run's metrics take the same). Pixels with a ground-truth
// depth in (0, kRange_m], not within kBandPx of a label boundary (a pixel whose
// (2·kBandPx + 1)² neighbourhood holds another label), labelled floor, wall or an obstacle at
// least kMinObstacleHeight_m tall. Truth: wall or obstacle (walls block the robot as much as
// boxes do). Detected: map ≥ kDefaultObstacleThreshold; unknown (NaN) is not detected — an
// obstacle left unknown is a miss, unknown floor is no false alarm (the RCM lets unknown conduct
// by default, so this is what the planner sees). Obstacles lower than kMinObstacleHeight_m and
// their bands are left out.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/obstacle_map.h"
#include "obstacle_test_pairs.h"
#include "sim/ground_truth.h"
#include "sim/obstacle_score.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/scene_geometry.h"

namespace fbn::sim {
namespace {

using test::ObstaclePair;

constexpr double kRange_m = 3.0;
constexpr int kBandPx = 2;
constexpr double kMinObstacleHeight_m = 0.05;
constexpr double kMinPrecision = 0.95;
constexpr double kMinRecall = 0.95;
/// A scene must put at least this many obstacle pixels into the score to count.
constexpr long kMinScoredObstaclePixels = 200;
/// "Found": at least this many detected pixels within kMarkerNearPx of the marker's label (which
/// has 28 at 320×240), at least one on the label, and fewer than this many in the control window.
constexpr int kMinMarkerPixels = 10;
/// Flow-based depth spreads the 2 px tall marker by a few pixels: its neighbourhood.
constexpr int kMarkerNearPx = 3;
constexpr int kMarkerControlShiftPx = 40;
/// The marker's label must not be smaller than this, or the scene is not what the test expects.
constexpr int kMinMarkerLabelPixels = 20;

/// One rendered pair per scene, shared by the tests of this binary.
const ObstaclePair& Pair(const std::string& scene_name) {
  static auto* cache = new std::map<std::string, ObstaclePair>;
  auto it = cache->find(scene_name);
  if (it == cache->end()) {
    it = cache->emplace(scene_name, test::RenderSidewaysPair(test::LibraryScene(scene_name))).first;
  }
  return it->second;
}

using Score = ObstacleScore;

/// The score defined at the top of this file (sim/obstacle_score.h), with a band of band_px.
/// Writes its picture as name_score.png.
Score ScoreMap(const cv::Mat& map, const ObstaclePair& pair, const std::string& name,
               int band_px = kBandPx) {
  cv::Mat picture;
  const Score s = ScoreObstacleMap(
      map, pair.before.labels, pair.before.depth_m, pair.scene,
      {.range_m = kRange_m, .band_px = band_px, .min_obstacle_height_m = kMinObstacleHeight_m},
      &picture);
  test::MaybeWritePng(picture, name + "_score");
  return s;
}

void Report(const char* what, const std::string& scene, const Score& s, int band_px = kBandPx) {
  std::printf(
      "%-16s %-11s band %d px: precision %.4f recall %.4f (TP %ld FP %ld FN %ld TN %ld; "
      "unknown: %ld obstacle, %ld floor px)\n",
      what, scene.c_str(), band_px, s.precision(), s.recall(), s.true_positive, s.false_positive,
      s.false_negative, s.true_negative, s.unknown_obstacle, s.unknown_floor);
}

/// Scores a map of a scene, prints it with the band and without, and returns the banded score.
Score ScoreAndReport(const cv::Mat& map, const ObstaclePair& pair, const std::string& scene,
                     const char* what) {
  test::MaybeWriteMapPng(map, scene + "_" + what);
  Report(what, scene, ScoreMap(map, pair, scene + "_" + what + "_noband", 0), 0);
  const Score s = ScoreMap(map, pair, scene + "_" + what);
  Report(what, scene, s);
  return s;
}

class ObstacleMapOnScene : public ::testing::TestWithParam<std::string> {};

TEST_P(ObstacleMapOnScene, GroundTruthDepthMeetsPrecisionAndRecall) {
  const ObstaclePair& pair = Pair(GetParam());
  const cv::Mat map = nav::BasicObstacleMap(pair.before.depth_m, pair.camera, pair.floor(),
                                            nav::ObstacleMapOptions::ForExactDepth());
  const Score s = ScoreAndReport(map, pair, GetParam(), "gt_depth");
  ASSERT_GE(s.obstacle_pixels(), kMinScoredObstaclePixels);
  EXPECT_GE(s.precision(), kMinPrecision);
  EXPECT_GE(s.recall(), kMinRecall);
}

TEST_P(ObstacleMapOnScene, GroundTruthDepthWithTheDefaultsMeetsPrecisionAndRecall) {
  const ObstaclePair& pair = Pair(GetParam());
  const cv::Mat map = nav::BasicObstacleMap(pair.before.depth_m, pair.camera, pair.floor());
  const Score s = ScoreAndReport(map, pair, GetParam(), "gt_depth_defaults");
  ASSERT_GE(s.obstacle_pixels(), kMinScoredObstaclePixels);
  EXPECT_GE(s.precision(), kMinPrecision);
  EXPECT_GE(s.recall(), kMinRecall);
}

// Depth from the exact flow (FlowFromDepth) through eq. 2.4 and the default map: the precision
// the flow would give if it were exact, so that a shortfall from estimated depth is the flow's.
// Recall is not asserted: eq. 2.4 leaves textureless faces unknown (single_box's walls, which
// the filling then misses).
TEST_P(ObstacleMapOnScene, DepthFromExactFlowMeetsPrecision) {
  const ObstaclePair& pair = Pair(GetParam());
  const cv::Mat flow =
      FlowFromDepth(pair.before.depth_m, pair.camera, pair.before.X_WC, pair.after.X_WC);
  const nav::DepthMap depth = nav::DepthFromFlow(flow, pair.before.image, pair.camera, pair.X_C2C1);
  const cv::Mat map = nav::BasicObstacleMap(depth.depth_m, pair.camera, pair.floor());
  const Score s = ScoreAndReport(map, pair, GetParam(), "exact_flow_depth");
  ASSERT_GE(s.obstacle_pixels(), kMinScoredObstaclePixels);
  EXPECT_GE(s.precision(), kMinPrecision);
}

// From estimated depth, the map stage 4 makes of the pair (ObstacleMapFromPair: the basic map
// checked against the images, nav/floor_layer_check.h; the navigator plans on it with
// NavigatorOptions::plan_on_checked_obstacles). The basic map alone is scored beside it, not
// asserted: its precision is 0.75–0.87 (the ramps of false obstacles beside every obstacle,
// docs/obstacles.md).
TEST_P(ObstacleMapOnScene, EstimatedDepthMeetsPrecisionAndRecall) {
  const ObstaclePair& pair = Pair(GetParam());
  const Score basic =
      ScoreAndReport(nav::BasicObstacleMap(pair.estimated.depth_m, pair.camera, pair.floor()), pair,
                     GetParam(), "estimated_depth_basic");
  const Score s =
      ScoreAndReport(test::EstimatedObstacleMap(pair), pair, GetParam(), "estimated_depth");
  ASSERT_GE(s.obstacle_pixels(), kMinScoredObstaclePixels);
  RecordProperty("precision", std::to_string(s.precision()));
  RecordProperty("recall", std::to_string(s.recall()));
  RecordProperty("basic_map_precision", std::to_string(basic.precision()));
  EXPECT_GE(s.precision(), kMinPrecision);
  EXPECT_GE(s.recall(), kMinRecall);
}

INSTANTIATE_TEST_SUITE_P(Scenes, ObstacleMapOnScene,
                         ::testing::Values("paper_room", "single_box", "clutter"));

/// Detected pixels on the marker's label, within kMarkerNearPx of it, and in the same
/// neighbourhood shifted sideways by kMarkerControlShiftPx (floor at the same range: a control
/// for false alarms there).
struct MarkerHits {
  int label_px = 0, on_marker_px = 0, near_px = 0, control_px = 0;
};

MarkerHits FindMarker(const cv::Mat& map, const ObstaclePair& pair) {
  const ObstacleSpec& marker = pair.scene.obstacles.at(0);
  const cv::Mat label = pair.before.labels == ObstacleLabel(marker.id);
  cv::Mat near;
  cv::dilate(label, near, cv::Mat::ones(2 * kMarkerNearPx + 1, 2 * kMarkerNearPx + 1, CV_8U));
  cv::Mat control = cv::Mat::zeros(near.size(), CV_8U);
  const cv::Rect r = cv::boundingRect(near);
  near(r).copyTo(control(r + cv::Point(kMarkerControlShiftPx, 0)));
  const cv::Mat detected = nav::ObstacleMask(map);
  return {cv::countNonZero(label), cv::countNonZero(detected & label),
          cv::countNonZero(detected & near), cv::countNonZero(detected & control)};
}

void ExpectFound(const MarkerHits& hits) {
  ASSERT_GE(hits.label_px, kMinMarkerLabelPixels);
  EXPECT_GE(hits.near_px, kMinMarkerPixels);
  EXPECT_GE(hits.on_marker_px, 1);
  EXPECT_LT(hits.control_px, kMinMarkerPixels);
}

class MarkerScene : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(pair_.scene.obstacles.size(), 1u);
    ASSERT_LT(ObstacleHeight_m(pair_.scene.obstacles[0]), kMinObstacleHeight_m);
  }
  const ObstaclePair& pair_ = Pair("marker");
};

TEST_F(MarkerScene, TheTwoCentimetreMarkerIsFoundFromGroundTruthDepth) {
  const cv::Mat map = nav::BasicObstacleMap(pair_.before.depth_m, pair_.camera, pair_.floor(),
                                            nav::ObstacleMapOptions::ForExactDepth());
  test::MaybeWriteMapPng(map, "marker_gt_depth");
  const MarkerHits hits = FindMarker(map, pair_);
  std::printf(
      "marker, GT depth: %d of %d label px detected, %d within %d px (control window: %d)\n",
      hits.on_marker_px, hits.label_px, hits.near_px, kMarkerNearPx, hits.control_px);
  ExpectFound(hits);
}

TEST_F(MarkerScene, TheTwoCentimetreMarkerIsFoundFromEstimatedDepth) {
  const cv::Mat map = test::EstimatedObstacleMap(pair_);
  test::MaybeWriteMapPng(map, "marker_estimated_depth");
  const MarkerHits hits = FindMarker(map, pair_);
  std::printf(
      "marker, estimated depth: %d of %d label px detected, %d within %d px (control window: "
      "%d)\n",
      hits.on_marker_px, hits.label_px, hits.near_px, kMarkerNearPx, hits.control_px);
  RecordProperty("marker_label_pixels_detected", hits.on_marker_px);
  ExpectFound(hits);
}

}  // namespace
}  // namespace fbn::sim
