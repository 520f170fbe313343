// The basic obstacle map (paper section 2.4) on rendered scenes against the renderer's label
// image, from ground-truth depth and from depth estimated by our flow (the paper's 5 cm sideways
// pair, eq. 2.4). docs/obstacles.md defines the scores and records the figures.
//
// Score. Pixels with a ground-truth depth in (0, kRange_m], not within kBandPx of a label
// boundary (a pixel whose (2·kBandPx + 1)² neighbourhood holds another label), labelled floor,
// wall or an obstacle at least kMinObstacleHeight_m tall. Truth: wall or obstacle (walls block
// the robot as much as boxes do). Detected: map ≥ kDefaultObstacleThreshold; unknown (NaN) is
// not detected — an obstacle left unknown is a miss, unknown floor is not a false alarm.
// Obstacles lower than kMinObstacleHeight_m and their bands are left out of the score.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/depth.h"
#include "nav/floor_plane.h"
#include "nav/flow_prior.h"
#include "nav/lk_hs_flow.h"
#include "nav/obstacle_map.h"
#include "sim/camera_mount.h"
#include "sim/ground_truth.h"
#include "sim/motion_script.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/world.h"

namespace fbn::sim {
namespace {

constexpr char kSidewaysMotion[] = "rotate -90deg; translate 0.05; rotate 90deg";
constexpr double kRange_m = 3.0;
constexpr int kBandPx = 2;
constexpr double kMinObstacleHeight_m = 0.05;
constexpr double kMinPrecision = 0.95;
constexpr double kMinRecall = 0.95;
/// A scene must put at least this many obstacle pixels into the score to count.
constexpr long kMinScoredObstaclePixels = 200;

double ObstacleHeight_m(const ObstacleSpec& o) {
  switch (o.shape) {
    case ShapeType::kBox:
      return o.size_m.z();
    case ShapeType::kCylinder:
      return o.lying ? 2.0 * o.radius_m : o.length_m;
    case ShapeType::kSphere:
      return 2.0 * o.radius_m;
  }
  return 0.0;
}

struct Rendered {
  Scene scene;
  nav::PinholeCamera camera = nav::PinholeCamera::Wat902a();
  RenderedFrame before, after;
  Eigen::Isometry3d X_C2C1;
  cv::Mat prior;
  nav::DepthMap estimated;
};

nav::DepthMap EstimateDepth(const Rendered& r, const nav::LkHsFlowOptions& options) {
  nav::LkHsFlow flow(options);
  const cv::Mat f = flow.Compute(r.before.image, r.after.image, &r.prior);
  return nav::DepthFromFlow(f, r.before.image, r.camera, r.X_C2C1);
}

Rendered RenderPair(const std::string& scene_name) {
  Rendered r;
  r.scene = LoadScene(std::string(FBN_SOURCE_DIR "/scenes/") + scene_name + ".yaml");
  Renderer renderer(r.scene);
  World world(r.scene);
  r.camera = renderer.camera();
  const Eigen::Isometry3d X_WC1_odometry = CameraInWorld(world.odometry_pose(), r.scene.camera);
  r.before = renderer.Render(CameraInWorld(world.ground_truth_pose(), r.scene.camera), {}, 1);
  RunMotionScript(world, ParseMotionScript(kSidewaysMotion));
  r.after = renderer.Render(CameraInWorld(world.ground_truth_pose(), r.scene.camera), {}, 2);
  const Eigen::Isometry3d X_WC2_odometry = CameraInWorld(world.odometry_pose(), r.scene.camera);
  r.X_C2C1 = r.after.X_WC.inverse() * r.before.X_WC;
  r.prior = nav::FloorPriorFlow(r.camera, nav::FloorPlane::FromCameraPose(X_WC1_odometry),
                                X_WC2_odometry.inverse() * X_WC1_odometry);
  r.estimated = EstimateDepth(r, {});
  return r;
}

const Rendered& Pair(const std::string& scene_name) {
  static std::map<std::string, Rendered>* cache = new std::map<std::string, Rendered>;
  auto it = cache->find(scene_name);
  if (it == cache->end()) it = cache->emplace(scene_name, RenderPair(scene_name)).first;
  return it->second;
}

nav::FloorPlane Floor(const Rendered& r) { return nav::FloorPlane::FromCameraPose(r.before.X_WC); }

/// Writes a map as an 8-bit PNG (0 floor … 255 obstacle, unknown mid-grey 128 with a dot
/// pattern) when FBN_OBSTACLE_PNG_DIR names a directory.
void MaybeWritePng(const cv::Mat& map, const std::string& name) {
  const char* dir = std::getenv("FBN_OBSTACLE_PNG_DIR");
  if (dir == nullptr) return;
  cv::Mat out(map.size(), CV_8UC3);
  for (int l = 0; l < map.rows; ++l) {
    for (int k = 0; k < map.cols; ++k) {
      const float v = map.at<float>(l, k);
      out.at<cv::Vec3b>(l, k) =
          std::isnan(v) ? cv::Vec3b(255, 0, 0)
                        : cv::Vec3b::all(static_cast<unsigned char>(std::lround(255.0 * v)));
    }
  }
  cv::imwrite((std::filesystem::path(dir) / (name + ".png")).string(), out);
}

struct Score {
  long true_positive = 0, false_positive = 0, false_negative = 0, true_negative = 0;
  long unknown_obstacle = 0, unknown_floor = 0;
  double precision() const {
    return static_cast<double>(true_positive) / std::max(1L, true_positive + false_positive);
  }
  double recall() const {
    return static_cast<double>(true_positive) / std::max(1L, true_positive + false_negative);
  }
};

/// The score defined at the top of this file.
Score ScoreMap(const cv::Mat& map, const Rendered& r, const std::string& name = "") {
  cv::Mat overlay(map.size(), CV_8UC3, cv::Scalar(64, 64, 64));
  cv::Mat label_max, label_min;
  const cv::Mat kernel = cv::Mat::ones(2 * kBandPx + 1, 2 * kBandPx + 1, CV_8U);
  cv::dilate(r.before.labels, label_max, kernel);
  cv::erode(r.before.labels, label_min, kernel);
  std::map<int, bool> tall;  // label → counts as an obstacle in the score
  for (const ObstacleSpec& o : r.scene.obstacles) {
    tall[ObstacleLabel(o.id)] = ObstacleHeight_m(o) >= kMinObstacleHeight_m;
  }
  Score s;
  for (int l = 0; l < map.rows; ++l) {
    for (int k = 0; k < map.cols; ++k) {
      const float z = r.before.depth_m.at<float>(l, k);
      const unsigned char label = r.before.labels.at<unsigned char>(l, k);
      if (z == nav::kInvalidDepth_m || z > kRange_m) continue;
      if (label_max.at<unsigned char>(l, k) != label_min.at<unsigned char>(l, k)) continue;
      if (label == kLabelNone) continue;
      if (label >= kLabelObstacle0 && !tall.at(label)) continue;
      const bool truth = label != kLabelFloor;
      const float v = map.at<float>(l, k);
      const bool detected = v >= nav::kDefaultObstacleThreshold;  // false for NaN
      if (std::isnan(v)) ++(truth ? s.unknown_obstacle : s.unknown_floor);
      if (truth && detected) ++s.true_positive;
      if (truth && !detected) ++s.false_negative;
      if (!truth && detected) ++s.false_positive;
      if (!truth && !detected) ++s.true_negative;
      overlay.at<cv::Vec3b>(l, k) =
          truth ? (detected ? cv::Vec3b(255, 255, 255) : cv::Vec3b(255, 0, 0))
                : (detected ? cv::Vec3b(0, 0, 255) : cv::Vec3b(0, 0, 0));
    }
  }
  if (const char* dir = std::getenv("FBN_OBSTACLE_PNG_DIR"); dir != nullptr && !name.empty()) {
    cv::imwrite((std::filesystem::path(dir) / (name + "_score.png")).string(), overlay);
  }
  return s;
}

void Report(const char* what, const std::string& scene, const Score& s) {
  std::printf(
      "%s %-11s precision %.4f recall %.4f (TP %ld FP %ld FN %ld TN %ld; unknown: %ld obstacle, "
      "%ld floor px)\n",
      what, scene.c_str(), s.precision(), s.recall(), s.true_positive, s.false_positive,
      s.false_negative, s.true_negative, s.unknown_obstacle, s.unknown_floor);
}

class ObstacleMapOnScene : public ::testing::TestWithParam<std::string> {};

TEST_P(ObstacleMapOnScene, GroundTruthDepthMeetsPrecisionAndRecall) {
  const Rendered& r = Pair(GetParam());
  const cv::Mat map = nav::BasicObstacleMap(r.before.depth_m, r.camera, Floor(r));
  MaybeWritePng(map, GetParam() + "_gt_basic");
  const Score s = ScoreMap(map, r, GetParam() + "_gt");
  Report("GT depth       ", GetParam(), s);
  ASSERT_GE(s.true_positive + s.false_negative, kMinScoredObstaclePixels);
  EXPECT_GE(s.precision(), kMinPrecision);
  EXPECT_GE(s.recall(), kMinRecall);
}

TEST_P(ObstacleMapOnScene, EstimatedDepth) {
  const Rendered& r = Pair(GetParam());
  const cv::Mat map = nav::BasicObstacleMap(r.estimated.depth_m, r.camera, Floor(r));
  MaybeWritePng(map, GetParam() + "_est_basic");
  const Score s = ScoreMap(map, r, GetParam() + "_est");
  Report("estimated depth", GetParam(), s);
  ASSERT_GE(s.true_positive + s.false_negative, kMinScoredObstaclePixels);
}

INSTANTIATE_TEST_SUITE_P(Scenes, ObstacleMapOnScene,
                         ::testing::Values("paper_room", "single_box", "clutter"));

}  // namespace
}  // namespace fbn::sim
