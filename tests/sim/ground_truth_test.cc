// Per-pair ground truth: exact flow against independent projections and the closed form of a
// sideways move, occlusion against labels, warping, and the depth PNG encoding.

#include "sim/ground_truth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "nav/floor_plane.h"
#include "sim/camera_mount.h"
#include "sim/renderer.h"
#include "tests/sim/test_scenes.h"

namespace fbn::sim {
namespace {

constexpr double kFlowTolPx = 1e-3;               // float flow vs double reference
constexpr double kWarpExactTol = 1e-3;            // bilinear warp of a linear ramp, grey levels
constexpr double kPngDepthTol_m = 0.0005 + 1e-6;  // half a millimetre, plus float rounding
constexpr double kSidewaysStep_m = 0.05;          // the paper's sideways move
constexpr double kNoisySigma = 2.0;               // grey levels
// Warp residual bounds, RMS over non-occluded floor/obstacle pixels in grey levels. Noise-free,
// what is left is resampling (bilinear warp of the rendered texture) and texture-filter LOD
// differences between the views. With noise, the residual I1 − warp(I2) carries σ from I1 and
// ≤ σ from the bilinearly averaged I2, so ≤ √2·σ plus the noise-free part.
// Measured (320×240 / 640×480): 0.80 / 0.70 overall (the checkered box and silhouettes of
// curved obstacles dominate), 0.40 / 0.34 on the floor alone (8-bit quantisation of both
// images accounts for ≈0.37), 2.73 / 2.71 with σ = 2.
constexpr double kMaxNoiseFreeWarpRms = 0.9;
constexpr double kMaxNoiseFreeFloorWarpRms = 0.5;
constexpr double kMaxNoisyWarpRms = 1.25 * std::numbers::sqrt2 * kNoisySigma;
constexpr double kMinValidFraction = 0.5;

using test::PaperRoom;

/// The robot's pose after turning −90°, translating d, turning +90°: d to its right.
Pose2 SidewaysRight(const Pose2& pose, double d_m) {
  return {pose.x_m + d_m * std::sin(pose.yaw_rad), pose.y_m - d_m * std::cos(pose.yaw_rad),
          pose.yaw_rad};
}

TEST(FlowFromDepth, MatchesRayFloorIntersectionsProjectedIntoView2) {
  const Scene scene = PaperRoom();
  const nav::PinholeCamera camera = CameraModel(scene.camera);
  const Eigen::Isometry3d X_WC1 = CameraInWorld({-2.0, 0.3, 0.2}, scene.camera);
  const Eigen::Isometry3d X_WC2 = CameraInWorld({-1.85, 0.25, 0.28}, scene.camera);
  const cv::Mat depth1_m =
      nav::FloorPlane::FromCameraPose(X_WC1).DepthMap(camera, /*max_depth_m=*/20.0);
  const cv::Mat flow = FlowFromDepth(depth1_m, camera, X_WC1, X_WC2);
  ASSERT_EQ(flow.type(), CV_32FC2);
  int checked = 0;
  int unknown = 0;
  for (int l = 0; l < camera.height_px(); ++l) {
    for (int k = 0; k < camera.width_px(); ++k) {
      const cv::Vec2f f = flow.at<cv::Vec2f>(l, k);
      if (depth1_m.at<float>(l, k) == nav::kInvalidDepth_m) {
        EXPECT_TRUE(std::isnan(f[0]) && std::isnan(f[1])) << k << ", " << l;
        ++unknown;
        continue;
      }
      // Independent: intersect the pixel's world ray with z = 0, project into camera 2.
      const Eigen::Vector3d d_W = X_WC1.rotation() * camera.Normalized(k, l);
      const Eigen::Vector3d c_W = X_WC1.translation();
      const Eigen::Vector3d p_W = c_W - (c_W.z() / d_W.z()) * d_W;
      const Eigen::Vector3d p_C2 = X_WC2.rotation().transpose() * (p_W - X_WC2.translation());
      ASSERT_GT(p_C2.z(), 0.0);
      const Eigen::Vector2d pixel2 = camera.Project(p_C2);
      EXPECT_NEAR(f[0], pixel2.x() - k, kFlowTolPx) << k << ", " << l;
      EXPECT_NEAR(f[1], pixel2.y() - l, kFlowTolPx) << k << ", " << l;
      ++checked;
    }
  }
  EXPECT_GT(checked, camera.width_px() * camera.height_px() / 2);
  EXPECT_GT(unknown, 0);  // the rows above the horizon
}

TEST(FlowFromDepth, PointsBehindCamera2AreUnknown) {
  const nav::PinholeCamera camera = nav::PinholeCamera::Wat902a(32, 24);
  const cv::Mat depth(24, 32, CV_32FC1, cv::Scalar(1.0));
  Eigen::Isometry3d X_WC2 = Eigen::Isometry3d::Identity();
  X_WC2.translation() = Eigen::Vector3d(0.0, 0.0, 2.0);  // two metres ahead: all behind it
  const cv::Mat flow = FlowFromDepth(depth, camera, Eigen::Isometry3d::Identity(), X_WC2);
  for (int l = 0; l < flow.rows; ++l) {
    for (int k = 0; k < flow.cols; ++k) EXPECT_TRUE(std::isnan(flow.at<cv::Vec2f>(l, k)[0]));
  }
}

/// A rendered pair before and after a sideways move of 5 cm to the right.
struct SidewaysPair {
  Scene scene;
  nav::PinholeCamera camera;
  RenderedFrame frame1;
  RenderedFrame frame2;
  cv::Mat flow;
  cv::Mat occluded;
};

SidewaysPair RenderSideways(double image_sigma, int width = 320, int height = 240) {
  Scene scene = PaperRoom();
  scene.noise.image_sigma = image_sigma;
  Renderer renderer(scene, {.width_px = width, .height_px = height});
  const Pose2 pose1 = scene.robot.start;
  const Pose2 pose2 = SidewaysRight(pose1, kSidewaysStep_m);
  const Eigen::Isometry3d X_WC1 = CameraInWorld(pose1, scene.camera);
  const Eigen::Isometry3d X_WC2 = CameraInWorld(pose2, scene.camera);
  RenderedFrame frame1 = renderer.Render(X_WC1, {}, 101);
  RenderedFrame frame2 = renderer.Render(X_WC2, {}, 102);
  const nav::PinholeCamera camera = renderer.camera();
  cv::Mat flow = FlowFromDepth(frame1.depth_m, camera, X_WC1, X_WC2);
  cv::Mat occluded = OcclusionMask(flow, frame1.depth_m, frame2.depth_m, camera, X_WC1, X_WC2);
  return {scene, camera, frame1, frame2, flow, occluded};
}

TEST(FlowFromDepth, SidewaysMoveGivesHorizontalFlowInverseToDepth) {
  const SidewaysPair pair = RenderSideways(0.0);
  // The camera moves +x_C by 5 cm without turning: u = −α_x·T/Z, v = 0 for every pixel.
  int checked = 0;
  for (int l = 0; l < pair.camera.height_px(); ++l) {
    for (int k = 0; k < pair.camera.width_px(); ++k) {
      const float z = pair.frame1.depth_m.at<float>(l, k);
      if (z == nav::kInvalidDepth_m) continue;
      const cv::Vec2f f = pair.flow.at<cv::Vec2f>(l, k);
      EXPECT_NEAR(f[0], -pair.camera.alpha_x_px() * kSidewaysStep_m / z, kFlowTolPx);
      EXPECT_NEAR(f[1], 0.0, kFlowTolPx);
      ++checked;
    }
  }
  EXPECT_EQ(checked, cv::countNonZero(pair.frame1.labels));
}

TEST(FlowFromDepth, AgreesWithWorldPointsBuiltFromRenderedDepth) {
  Scene scene = PaperRoom();
  Renderer renderer(scene);
  const nav::PinholeCamera& camera = renderer.camera();
  const Eigen::Isometry3d X_WC1 = CameraInWorld(scene.robot.start, scene.camera);
  const Eigen::Isometry3d X_WC2 = CameraInWorld({-2.3, 0.1, 0.15}, scene.camera);
  const RenderedFrame frame1 = renderer.Render(X_WC1, {}, 1);
  const cv::Mat flow = FlowFromDepth(frame1.depth_m, camera, X_WC1, X_WC2);
  const Eigen::Matrix3d R_C2W = X_WC2.rotation().transpose();
  int checked = 0;
  for (int l = 0; l < camera.height_px(); l += 3) {
    for (int k = 0; k < camera.width_px(); k += 3) {
      const double z = frame1.depth_m.at<float>(l, k);
      if (z == nav::kInvalidDepth_m) continue;
      // p_W = c₁ + Z·R_WC1·K⁻¹(k, l, 1), then p_C2 = R_C2W·(p_W − c₂), then eq. 2.1.
      const Eigen::Vector3d ray_C1((k - camera.c_x_px()) / camera.alpha_x_px(),
                                   (l - camera.c_y_px()) / camera.alpha_y_px(), 1.0);
      const Eigen::Vector3d p_W = X_WC1.translation() + z * (X_WC1.rotation() * ray_C1);
      const Eigen::Vector3d p_C2 = R_C2W * (p_W - X_WC2.translation());
      const double k2 = camera.alpha_x_px() * p_C2.x() / p_C2.z() + camera.c_x_px();
      const double l2 = camera.alpha_y_px() * p_C2.y() / p_C2.z() + camera.c_y_px();
      const cv::Vec2f f = flow.at<cv::Vec2f>(l, k);
      EXPECT_NEAR(f[0], k2 - k, kFlowTolPx);
      EXPECT_NEAR(f[1], l2 - l, kFlowTolPx);
      ++checked;
    }
  }
  EXPECT_GT(checked, 5000);
}

TEST(OcclusionMask, AgreesWithTheLabelsOfView2) {
  const SidewaysPair pair = RenderSideways(0.0);
  const int w = pair.camera.width_px();
  const int h = pair.camera.height_px();
  int hidden_floor = 0;
  int seen_floor = 0;
  for (int l = 0; l < h; ++l) {
    for (int k = 0; k < w; ++k) {
      const cv::Vec2f f = pair.flow.at<cv::Vec2f>(l, k);
      const std::uint8_t mask = pair.occluded.at<std::uint8_t>(l, k);
      if (std::isnan(f[0])) {
        EXPECT_EQ(mask, kOccluded);
        continue;
      }
      const double k2 = k + f[0];
      const double l2 = l + f[1];
      if (k2 < 0.0 || k2 > w - 1 || l2 < 0.0 || l2 > h - 1) {
        EXPECT_EQ(mask, kOccluded) << "leaves the image: " << k << ", " << l;
        continue;
      }
      if (pair.frame1.labels.at<std::uint8_t>(l, k) != kLabelFloor) continue;
      // The four pixels around the floor point's location in view 2, by label.
      const int k0 = std::min(static_cast<int>(k2), w - 2);
      const int l0 = std::min(static_cast<int>(l2), h - 2);
      int floor_neighbours = 0;
      int obstacle_neighbours = 0;
      for (int dl = 0; dl < 2; ++dl) {
        for (int dk = 0; dk < 2; ++dk) {
          const std::uint8_t label2 = pair.frame2.labels.at<std::uint8_t>(l0 + dl, k0 + dk);
          floor_neighbours += label2 == kLabelFloor;
          obstacle_neighbours += label2 >= kLabelObstacle0;
        }
      }
      if (obstacle_neighbours == 4) {
        EXPECT_EQ(mask, kOccluded) << "floor behind an obstacle in view 2: " << k << ", " << l;
        ++hidden_floor;
      } else if (floor_neighbours == 4) {
        EXPECT_EQ(mask, kVisible) << "floor seen in view 2: " << k << ", " << l;
        ++seen_floor;
      }
    }
  }
  std::printf("[ figures  ] occlusion: %d floor pixels hidden in view 2, %d seen\n", hidden_floor,
              seen_floor);
  EXPECT_GT(hidden_floor, 20);  // a 5 cm move uncovers/covers strips beside each obstacle
  EXPECT_GT(seen_floor, w * h / 3);
}

/// True when the four pixels around (k2, l2) in view 2 all carry label: the bilinear warp then
/// samples one surface (at a contact line, such as a box's foot on the floor, two surfaces meet
/// at equal depth, so the occlusion mask rightly keeps the pixel, but the warp mixes albedos).
bool SupportOnOneSurface(const cv::Mat& labels2, double k2, double l2, std::uint8_t label) {
  const int k0 = std::min(static_cast<int>(k2), labels2.cols - 2);
  const int l0 = std::min(static_cast<int>(l2), labels2.rows - 2);
  for (int dl = 0; dl < 2; ++dl) {
    for (int dk = 0; dk < 2; ++dk) {
      if (labels2.at<std::uint8_t>(l0 + dl, k0 + dk) != label) return false;
    }
  }
  return true;
}

/// RMS of I1 − warp(I2) over non-occluded floor and obstacle pixels whose bilinear support in
/// view 2 lies on their own surface.
double WarpResidualRms(const SidewaysPair& pair, bool floor_only, int* count) {
  const cv::Mat warped = WarpByFlow(pair.frame2.image, pair.flow);
  double sum_sq = 0.0;
  int n = 0;
  for (int l = 0; l < warped.rows; ++l) {
    for (int k = 0; k < warped.cols; ++k) {
      const std::uint8_t label = pair.frame1.labels.at<std::uint8_t>(l, k);
      if (pair.occluded.at<std::uint8_t>(l, k) != kVisible) continue;
      if (label != kLabelFloor && (floor_only || label < kLabelObstacle0)) continue;
      const cv::Vec2f f = pair.flow.at<cv::Vec2f>(l, k);
      if (!SupportOnOneSurface(pair.frame2.labels, k + f[0], l + f[1], label)) continue;
      const float value = warped.at<float>(l, k);
      EXPECT_FALSE(std::isnan(value)) << k << ", " << l;
      const double r = pair.frame1.image.at<std::uint8_t>(l, k) - value;
      sum_sq += r * r;
      ++n;
    }
  }
  *count = n;
  return std::sqrt(sum_sq / std::max(n, 1));
}

class WarpResidual : public ::testing::TestWithParam<std::pair<int, int>> {};

TEST_P(WarpResidual, SecondImageWarpedBackMatchesTheFirst) {
  const auto [width, height] = GetParam();
  const SidewaysPair clean = RenderSideways(0.0, width, height);
  const SidewaysPair noisy = RenderSideways(kNoisySigma, width, height);
  int n_clean = 0;
  int n_noisy = 0;
  int n_floor = 0;
  const double rms_clean = WarpResidualRms(clean, false, &n_clean);
  const double rms_floor = WarpResidualRms(clean, true, &n_floor);
  const double rms_noisy = WarpResidualRms(noisy, false, &n_noisy);
  std::printf(
      "[ figures  ] %dx%d sideways 5 cm: warp residual RMS %.3f (sigma 0; floor only "
      "%.3f), %.3f (sigma %.1f, bound %.3f) over %d pixels (%d floor)\n",
      width, height, rms_clean, rms_floor, rms_noisy, kNoisySigma, kMaxNoisyWarpRms, n_noisy,
      n_floor);
  EXPECT_GT(n_clean, kMinValidFraction * width * height);
  EXPECT_LE(rms_clean, kMaxNoiseFreeWarpRms);
  EXPECT_LE(rms_floor, kMaxNoiseFreeFloorWarpRms);
  EXPECT_LE(rms_noisy, kMaxNoisyWarpRms);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, WarpResidual,
                         ::testing::Values(std::pair{320, 240}, std::pair{640, 480}));

TEST(WarpByFlow, IsExactOnALinearRampAndNaNOutside) {
  cv::Mat ramp(20, 30, CV_32FC1);
  for (int l = 0; l < ramp.rows; ++l) {
    for (int k = 0; k < ramp.cols; ++k) ramp.at<float>(l, k) = 3.0f * k - 2.0f * l + 7.0f;
  }
  constexpr float kU = 1.25f;
  constexpr float kV = -0.5f;
  cv::Mat flow(ramp.size(), CV_32FC2, cv::Scalar(kU, kV));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  flow.at<cv::Vec2f>(10, 10) = cv::Vec2f(nan, nan);
  const cv::Mat warped = WarpByFlow(ramp, flow);
  for (int l = 0; l < ramp.rows; ++l) {
    for (int k = 0; k < ramp.cols; ++k) {
      const float value = warped.at<float>(l, k);
      const bool inside = k + kU <= ramp.cols - 1 && l + kV >= 0.0f;
      if (!inside || (k == 10 && l == 10)) {
        EXPECT_TRUE(std::isnan(value)) << k << ", " << l;
      } else {
        EXPECT_NEAR(value, 3.0 * (k + kU) - 2.0 * (l + kV) + 7.0, kWarpExactTol);
      }
    }
  }
}

TEST(DepthPng, RoundTripsToHalfAMillimetre) {
  cv::Mat depth_m(4, 5, CV_32FC1);
  for (int i = 0; i < 20; ++i) depth_m.at<float>(i / 5, i % 5) = 0.3f + 0.4137f * i;
  depth_m.at<float>(0, 0) = nav::kInvalidDepth_m;
  depth_m.at<float>(0, 1) = std::numeric_limits<float>::quiet_NaN();
  depth_m.at<float>(0, 2) = 70.0f;  // beyond 65.535 m
  const cv::Mat mm = DepthToMillimetres(depth_m);
  ASSERT_EQ(mm.type(), CV_16UC1);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 0), 0);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 1), 0);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 2), 0);
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "fbn_ground_truth_test_depth.png";
  WriteDepthPng(path, depth_m);
  const cv::Mat back = ReadDepthPng(path);
  std::filesystem::remove(path);
  ASSERT_EQ(back.type(), CV_32FC1);
  for (int i = 3; i < 20; ++i) {
    EXPECT_NEAR(back.at<float>(i / 5, i % 5), depth_m.at<float>(i / 5, i % 5), kPngDepthTol_m);
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(back.at<float>(0, i), nav::kInvalidDepth_m);
  EXPECT_THROW(ReadDepthPng(path), std::runtime_error);
}

}  // namespace
}  // namespace fbn::sim
