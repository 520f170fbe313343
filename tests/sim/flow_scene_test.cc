// Our flow and depth (eq. 2.4) on rendered pairs of the paper's room against the simulator's
// exact ground truth: the paper's 5 cm sideways move, 320×240, sensor noise on, floor prior.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/depth.h"
#include "nav/floor_plane.h"
#include "nav/flow.h"
#include "nav/flow_prior.h"
#include "nav/lk_hs_flow.h"
#include "sim/camera_mount.h"
#include "sim/ground_truth.h"
#include "sim/motion_script.h"
#include "sim/renderer.h"
#include "sim/world.h"

namespace fbn::sim {
namespace {

constexpr char kSidewaysMotion[] = "rotate -90deg; translate 0.05; rotate 90deg";
constexpr int kWidth_px = 320;
constexpr int kHeight_px = 240;
constexpr double kMaxFloorMedianEpe_px = 0.15;
constexpr double kMaxObstacleMedianEpe_px = 0.5;
constexpr double kDepthRange_m = 3.0;
constexpr double kMaxFloorMedianDepthRelError = 0.02;
constexpr double kMaxFloorP90DepthRelError = 0.05;
/// Depth must stay valid on most textured floor within kDepthRange_m (else invalidating
/// everything would pass the accuracy checks).
constexpr double kMinValidFloorFraction = 0.8;
/// Of the interior of a uniform-albedo face, at least this fraction must be marked invalid.
constexpr double kMinInvalidUniformFraction = 0.9;
/// Pixels of a face closer than this to its silhouette see the edge's texture.
constexpr int kFaceErosion_px = 6;

struct Pair {
  RenderedFrame before, after;
  nav::PinholeCamera camera = nav::PinholeCamera::Wat902a();
  Eigen::Isometry3d X_C2C1;           ///< ground truth motion (as motion.json has it)
  Eigen::Isometry3d X_C2C1_odometry;  ///< as the odometry sees it: the prior's input
  Eigen::Isometry3d X_WC1_odometry;
  cv::Mat flow_gt, occluded;
};

Pair RenderSideways(const Scene& scene) {
  Renderer renderer(scene, {.width_px = kWidth_px, .height_px = kHeight_px});
  World world(scene);
  Pair pair;
  pair.camera = renderer.camera();
  const Eigen::Isometry3d X_WC1_odometry = CameraInWorld(world.odometry_pose(), scene.camera);
  pair.before = renderer.Render(CameraInWorld(world.ground_truth_pose(), scene.camera), {}, 1);
  RunMotionScript(world, ParseMotionScript(kSidewaysMotion));
  pair.after = renderer.Render(CameraInWorld(world.ground_truth_pose(), scene.camera), {}, 2);
  const Eigen::Isometry3d X_WC2_odometry = CameraInWorld(world.odometry_pose(), scene.camera);
  pair.X_C2C1 = pair.after.X_WC.inverse() * pair.before.X_WC;
  pair.X_C2C1_odometry = X_WC2_odometry.inverse() * X_WC1_odometry;
  pair.X_WC1_odometry = X_WC1_odometry;
  pair.flow_gt = FlowFromDepth(pair.before.depth_m, pair.camera, pair.before.X_WC, pair.after.X_WC);
  pair.occluded = OcclusionMask(pair.flow_gt, pair.before.depth_m, pair.after.depth_m, pair.camera,
                                pair.before.X_WC, pair.after.X_WC);
  return pair;
}

cv::Mat PriorFlow(const Pair& pair) {
  return nav::FloorPriorFlow(pair.camera, nav::FloorPlane::FromCameraPose(pair.X_WC1_odometry),
                             pair.X_C2C1_odometry);
}

/// Visible pixels with the given label test.
template <typename LabelTest>
cv::Mat VisibleMask(const Pair& pair, LabelTest test) {
  cv::Mat mask(pair.occluded.size(), CV_8UC1);
  for (int l = 0; l < mask.rows; ++l) {
    for (int k = 0; k < mask.cols; ++k) {
      mask.at<unsigned char>(l, k) = pair.occluded.at<unsigned char>(l, k) == kVisible &&
                                             test(pair.before.labels.at<unsigned char>(l, k))
                                         ? 1
                                         : 0;
    }
  }
  return mask;
}

Scene PaperRoomScene() { return LoadScene(FBN_SOURCE_DIR "/scenes/paper_room.yaml"); }

class SidewaysPair : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    pair_ = new Pair(RenderSideways(PaperRoomScene()));
    const cv::Mat prior = PriorFlow(*pair_);
    nav::LkHsFlow flow;
    flow_ = new cv::Mat(flow.Compute(pair_->before.image, pair_->after.image, &prior));
  }
  static void TearDownTestSuite() {
    delete pair_;
    delete flow_;
  }
  static Pair* pair_;
  static cv::Mat* flow_;
};
Pair* SidewaysPair::pair_ = nullptr;
cv::Mat* SidewaysPair::flow_ = nullptr;

TEST_F(SidewaysPair, FloorFlowWithinTolerance) {
  const cv::Mat floor =
      VisibleMask(*pair_, [](unsigned char label) { return label == kLabelFloor; });
  const nav::FlowError e = nav::CompareFlow(pair_->flow_gt, *flow_, floor);
  const nav::FlowError prior = nav::CompareFlow(pair_->flow_gt, PriorFlow(*pair_), floor);
  std::printf("floor: median EPE %.4f px, mean %.4f px over %ld px (prior alone: median %.4f)\n",
              e.median_epe_px, e.mean_epe_px, e.pixel_count, prior.median_epe_px);
  ASSERT_GT(e.pixel_count, kWidth_px * kHeight_px / 4);
  EXPECT_LE(e.median_epe_px, kMaxFloorMedianEpe_px);
}

TEST_F(SidewaysPair, ObstacleFlowWithinTolerance) {
  const cv::Mat obstacles =
      VisibleMask(*pair_, [](unsigned char label) { return label >= kLabelObstacle0; });
  const nav::FlowError e = nav::CompareFlow(pair_->flow_gt, *flow_, obstacles);
  std::printf("obstacles: median EPE %.4f px, mean %.4f px over %ld px\n", e.median_epe_px,
              e.mean_epe_px, e.pixel_count);
  ASSERT_GT(e.pixel_count, 0);
  EXPECT_LE(e.median_epe_px, kMaxObstacleMedianEpe_px);
}

TEST_F(SidewaysPair, FloorDepthWithinTolerance) {
  const nav::DepthMap depth =
      nav::DepthFromFlow(*flow_, pair_->before.image, pair_->camera, pair_->X_C2C1);
  std::vector<double> rel_error;
  long floor_pixels = 0;
  for (int l = 0; l < kHeight_px; ++l) {
    for (int k = 0; k < kWidth_px; ++k) {
      const float z_gt = pair_->before.depth_m.at<float>(l, k);
      if (pair_->before.labels.at<unsigned char>(l, k) != kLabelFloor ||
          pair_->occluded.at<unsigned char>(l, k) != kVisible || z_gt > kDepthRange_m) {
        continue;
      }
      ++floor_pixels;
      const float z = depth.depth_m.at<float>(l, k);
      if (z == nav::kInvalidDepth_m) continue;
      rel_error.push_back(std::abs(z - z_gt) / z_gt);
    }
  }
  ASSERT_GT(floor_pixels, 0);
  const double valid_fraction = static_cast<double>(rel_error.size()) / floor_pixels;
  ASSERT_FALSE(rel_error.empty());
  std::sort(rel_error.begin(), rel_error.end());
  const double median = rel_error[rel_error.size() / 2];
  const double p90 = rel_error[rel_error.size() * 9 / 10];
  std::printf("floor depth to %.1f m: median rel. error %.4f, p90 %.4f, valid %.3f of %ld px\n",
              kDepthRange_m, median, p90, valid_fraction, floor_pixels);
  EXPECT_LE(median, kMaxFloorMedianDepthRelError);
  EXPECT_LE(p90, kMaxFloorP90DepthRelError);
  EXPECT_GE(valid_fraction, kMinValidFloorFraction);
}

TEST(UniformObstacle, TexturelessFaceMarkedInvalid) {
  Scene scene = PaperRoomScene();
  // A uniform-albedo box 1 m ahead of the robot, in full view.
  ObstacleSpec box;
  box.id = static_cast<int>(scene.obstacles.size()) + 1;
  box.name = "uniform_box";
  box.shape = ShapeType::kBox;
  box.position_W = {scene.robot.start.x_m + 1.1, scene.robot.start.y_m};
  box.size_m = {0.3, 0.5, 0.4};
  box.intensity = 0.6;
  box.pattern = SurfacePattern::kUniform;
  scene.obstacles.push_back(box);
  const Pair pair = RenderSideways(scene);
  const cv::Mat prior = PriorFlow(pair);
  nav::LkHsFlow flow;
  const cv::Mat f = flow.Compute(pair.before.image, pair.after.image, &prior);
  const nav::DepthMap depth = nav::DepthFromFlow(f, pair.before.image, pair.camera, pair.X_C2C1);
  cv::Mat face = pair.before.labels == ObstacleLabel(box.id);
  cv::erode(face, face, cv::Mat(), cv::Point(-1, -1), kFaceErosion_px);
  const int face_pixels = cv::countNonZero(face);
  ASSERT_GT(face_pixels, 0) << "the uniform box is not in view";
  const cv::Mat invalid = depth.depth_m == nav::kInvalidDepth_m;
  const int invalid_on_face = cv::countNonZero(invalid & face);
  const double fraction = static_cast<double>(invalid_on_face) / face_pixels;
  std::printf("uniform face: %.3f of %d interior px invalid\n", fraction, face_pixels);
  EXPECT_GE(fraction, kMinInvalidUniformFraction);
}

}  // namespace
}  // namespace fbn::sim
