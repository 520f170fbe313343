// The floor prior (paper 2.2, eq. 2.3) and eq. 2.4 against the simulator's exact flow: the prior
// is the exact flow of the floor; eq. 2.4 fed the exact flow gives back the rendered depth; the
// invalid rules fire where they should.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/depth.h"
#include "nav/floor_plane.h"
#include "nav/flow_prior.h"
#include "sim/camera_mount.h"
#include "sim/ground_truth.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace fbn::sim {
namespace {

constexpr double kPriorTol_px = 1e-3;  // float flow vs float flow from the same geometry
constexpr double kExactFlowDepthRelTol = 1e-3;
constexpr double kMaxDepth_m = 20.0;
constexpr double kSideways_m = 0.05;

Scene PaperRoomScene() { return LoadScene(FBN_SOURCE_DIR "/scenes/paper_room.yaml"); }

/// The robot's pose d to its right (the paper's sideways move).
Pose2 SidewaysRight(const Pose2& pose, double d_m) {
  return {pose.x_m + d_m * std::sin(pose.yaw_rad), pose.y_m - d_m * std::cos(pose.yaw_rad),
          pose.yaw_rad};
}

/// The paper room's first view and the exact flow of the sideways baseline move to the second.
struct SidewaysPair {
  Scene scene = PaperRoomScene();
  Renderer renderer{scene};
  const nav::PinholeCamera& camera = renderer.camera();
  Eigen::Isometry3d X_WC1 = CameraInWorld(scene.robot.start, scene.camera);
  Eigen::Isometry3d X_WC2 =
      CameraInWorld(SidewaysRight(scene.robot.start, kSideways_m), scene.camera);
  Eigen::Isometry3d X_C2C1 = X_WC2.inverse() * X_WC1;
  RenderedFrame before = renderer.Render(X_WC1, {}, 1);
  cv::Mat flow = FlowFromDepth(before.depth_m, camera, X_WC1, X_WC2);
};

TEST(FloorPriorFlow, IsTheExactFlowOfTheFloor) {
  const Scene scene = PaperRoomScene();
  const nav::PinholeCamera camera = CameraModel(scene.camera);
  const Eigen::Isometry3d X_WC1 = CameraInWorld(scene.robot.start, scene.camera);
  const Eigen::Isometry3d X_WC2 = CameraInWorld(
      {scene.robot.start.x_m + 0.04, scene.robot.start.y_m - 0.03, 0.05}, scene.camera);
  const nav::FloorPlane floor = nav::FloorPlane::FromCameraPose(X_WC1);
  const cv::Mat prior = nav::FloorPriorFlow(camera, floor, X_WC2.inverse() * X_WC1, kMaxDepth_m);
  const cv::Mat exact = FlowFromDepth(floor.DepthMap(camera, kMaxDepth_m), camera, X_WC1, X_WC2);
  int checked = 0;
  for (int l = 0; l < camera.height_px(); ++l) {
    for (int k = 0; k < camera.width_px(); ++k) {
      const cv::Vec2f e = exact.at<cv::Vec2f>(l, k), p = prior.at<cv::Vec2f>(l, k);
      if (!std::isfinite(e[0])) continue;
      ASSERT_NEAR(p[0], e[0], kPriorTol_px) << k << ", " << l;
      ASSERT_NEAR(p[1], e[1], kPriorTol_px) << k << ", " << l;
      ++checked;
    }
  }
  EXPECT_GT(checked, camera.width_px() * camera.height_px() / 2);
}

TEST(FloorPriorFlow, SidewaysMoveIsHorizontalAndInverseToDepth) {
  const Scene scene = PaperRoomScene();
  nav::PinholeCamera camera = CameraModel(scene.camera);
  // An untilted camera: its rows are parallel to the floor, so a sideways move is horizontal.
  CameraMountSpec level = scene.camera;
  level.tilt_rad = 0.0;
  const Eigen::Isometry3d X_WC1 = CameraInWorld(scene.robot.start, level);
  const Eigen::Isometry3d X_WC2 =
      CameraInWorld(SidewaysRight(scene.robot.start, kSideways_m), level);
  const nav::FloorPlane floor = nav::FloorPlane::FromCameraPose(X_WC1);
  const cv::Mat prior = nav::FloorPriorFlow(camera, floor, X_WC2.inverse() * X_WC1, kMaxDepth_m);
  const int l = camera.height_px() - 1;
  for (int k = 0; k < camera.width_px(); k += 16) {
    const double z = floor.Depth(camera.Normalized(k, l));
    ASSERT_GT(z, 0.0);
    const cv::Vec2f f = prior.at<cv::Vec2f>(l, k);
    // Moving right, the scene moves left by α_x·T/Z.
    EXPECT_NEAR(f[0], -camera.alpha_x_px() * kSideways_m / z, kPriorTol_px) << k;
    EXPECT_NEAR(f[1], 0.0, kPriorTol_px) << k;
  }
}

TEST(DepthFromFlow, ExactFlowGivesRenderedDepth) {
  const SidewaysPair pair;
  const nav::PinholeCamera& camera = pair.camera;
  nav::DepthOptions options;
  options.min_texture_eigenvalue = 0.0;  // judge eq. 2.4 alone
  const nav::DepthMap depth =
      nav::DepthFromFlow(pair.flow, pair.before.image, camera, pair.X_C2C1, options);
  int checked = 0;
  for (int l = 0; l < camera.height_px(); ++l) {
    for (int k = 0; k < camera.width_px(); ++k) {
      const float z = depth.depth_m.at<float>(l, k), z_gt = pair.before.depth_m.at<float>(l, k);
      if (z == nav::kInvalidDepth_m) continue;
      ASSERT_NE(z_gt, nav::kInvalidDepth_m) << k << ", " << l;
      ASSERT_NEAR(z, z_gt, kExactFlowDepthRelTol * z_gt) << k << ", " << l;
      ++checked;
    }
  }
  EXPECT_GT(checked, camera.width_px() * camera.height_px() / 2);
}

TEST(DepthFromFlow, ForwardMoveInvalidatesTheEpipoleAndUnknownFlow) {
  const nav::PinholeCamera camera = nav::PinholeCamera::Wat902a();
  // A fronto-parallel wall 2 m ahead, the camera moving 5 cm forward: the epipole is the image
  // centre, where the parallax vanishes.
  constexpr double kWall_m = 2.0, kForward_m = 0.05;
  Eigen::Isometry3d X_C2C1 = Eigen::Isometry3d::Identity();
  X_C2C1.translation() = Eigen::Vector3d(0.0, 0.0, -kForward_m);
  cv::Mat flow(camera.height_px(), camera.width_px(), CV_32FC2);
  for (int l = 0; l < flow.rows; ++l) {
    for (int k = 0; k < flow.cols; ++k) {
      const Eigen::Vector2d q = camera.Project(X_C2C1 * (kWall_m * camera.Normalized(k, l)));
      flow.at<cv::Vec2f>(l, k) =
          cv::Vec2f(static_cast<float>(q.x() - k), static_cast<float>(q.y() - l));
    }
  }
  flow.at<cv::Vec2f>(10, 10) = cv::Vec2f(std::nanf(""), std::nanf(""));
  cv::Mat image(camera.height_px(), camera.width_px(), CV_8UC1);
  cv::randu(image, 0, 255);
  const nav::DepthMap depth = nav::DepthFromFlow(flow, image, camera, X_C2C1);
  const int cx = static_cast<int>(camera.c_x_px()), cy = static_cast<int>(camera.c_y_px());
  EXPECT_EQ(depth.depth_m.at<float>(cy, cx), nav::kInvalidDepth_m);
  EXPECT_EQ(depth.depth_m.at<float>(10, 10), nav::kInvalidDepth_m);
  EXPECT_EQ(depth.confidence.at<float>(cy, cx), 0.0f);
  // Far from the epipole the parallax is ample and the depth exact.
  EXPECT_NEAR(depth.depth_m.at<float>(5, 5), kWall_m, kExactFlowDepthRelTol * kWall_m);
}

TEST(DepthFromFlow, GivenTextureGivesTheSameBytes) {
  const SidewaysPair pair;
  const nav::DepthOptions options;
  const nav::DepthMap whole =
      nav::DepthFromFlow(pair.flow, pair.before.image, pair.camera, pair.X_C2C1, options);
  const nav::DepthMap given = nav::DepthFromFlowAndTexture(
      pair.flow,
      nav::TextureEigenvalue(pair.before.image, options.texture_window_sigma_px,
                             options.texture_presmoothing_sigma_px),
      pair.camera, pair.X_C2C1, options);
  ASSERT_EQ(given.depth_m.size(), whole.depth_m.size());
  EXPECT_EQ(std::memcmp(given.depth_m.data, whole.depth_m.data,
                        whole.depth_m.total() * whole.depth_m.elemSize()),
            0);
  EXPECT_EQ(std::memcmp(given.confidence.data, whole.confidence.data,
                        whole.confidence.total() * whole.confidence.elemSize()),
            0);
  // Some pixels are invalid, and the given texture's confidence is 0 on every one of them.
  const cv::Mat invalid = given.depth_m == nav::kInvalidDepth_m;
  EXPECT_GT(cv::countNonZero(invalid), 0);
  cv::Mat confidence_of_invalid = given.confidence.clone();
  confidence_of_invalid.setTo(0.0, invalid == 0);
  EXPECT_EQ(cv::countNonZero(confidence_of_invalid), 0);
  const cv::Mat half(pair.camera.height_px() / 2, pair.camera.width_px() / 2, CV_32FC1,
                     cv::Scalar(1.0));
  EXPECT_THROW(nav::DepthFromFlowAndTexture(pair.flow, half, pair.camera, pair.X_C2C1, options),
               std::invalid_argument);
}

TEST(TextureEigenvalue, AnyThreadCountGivesTheWholeImageFiltersBytes) {
  // The filters run over bands of rows, one a thread: the bytes of the whole-image filters.
  const Scene scene = PaperRoomScene();
  Renderer renderer(scene);
  const cv::Mat image =
      renderer.Render(CameraInWorld(scene.robot.start, scene.camera), {}, 1).image;
  const double window = 2.0, presmoothing = 0.8;
  cv::Mat i;
  image.convertTo(i, CV_32F, 1.0 / 255.0);
  cv::GaussianBlur(i, i, cv::Size(0, 0), presmoothing, presmoothing, cv::BORDER_REPLICATE);
  const cv::Mat kx = (cv::Mat_<float>(1, 5) << 1.0f / 12, -8.0f / 12, 0.0f, 8.0f / 12, -1.0f / 12);
  cv::Mat ix, iy;
  cv::filter2D(i, ix, CV_32F, kx, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
  cv::filter2D(i, iy, CV_32F, kx.t(), cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
  cv::Mat a = ix.mul(ix), b = ix.mul(iy), c = iy.mul(iy);
  for (cv::Mat* m : {&a, &b, &c}) {
    cv::GaussianBlur(*m, *m, cv::Size(0, 0), window, window, cv::BORDER_REPLICATE);
  }
  cv::Mat expected(image.size(), CV_32FC1);
  for (int l = 0; l < image.rows; ++l) {
    for (int k = 0; k < image.cols; ++k) {
      const double ja = a.at<float>(l, k), jb = b.at<float>(l, k), jc = c.at<float>(l, k);
      expected.at<float>(l, k) = static_cast<float>(
          std::max(0.0, 0.5 * (ja + jc) - std::sqrt(0.25 * (ja - jc) * (ja - jc) + jb * jb)));
    }
  }
  const int threads = cv::getNumThreads();
  for (int n : {1, 2, 5}) {
    cv::setNumThreads(n);
    const cv::Mat got = nav::TextureEigenvalue(image, window, presmoothing);
    EXPECT_EQ(std::memcmp(got.data, expected.data, expected.total() * sizeof(float)), 0)
        << n << " threads";
  }
  cv::setNumThreads(threads);
}

TEST(DepthOptions, ValidatorNamesBadFields) {
  nav::DepthOptions o;
  EXPECT_TRUE(o.Problems().empty());
  o.min_parallax_px = -1.0;
  o.max_depth_m = 0.0;
  const std::string problems = o.Problems();
  EXPECT_NE(problems.find("min_parallax_px"), std::string::npos);
  EXPECT_NE(problems.find("max_depth_m"), std::string::npos);
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace fbn::sim
