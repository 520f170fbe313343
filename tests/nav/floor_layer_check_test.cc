// Stage 4's check against the images (nav/floor_layer_check.h) on closed-form views: boxes on a
// textured floor, ray-cast from the WAT-902A before and after the paper's 5 cm sideways move, so
// image 2 is exactly what the geometry makes of image 1 (plus sensor noise). The estimated flow
// is the exact flow with the fault the check is for put in by hand: a ramp beside each box along
// the image rows, from the box's flow at its edge to the floor's kRampPx further.

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/depth.h"
#include "nav/floor_layer_check.h"
#include "nav/flow_prior.h"
#include "nav/obstacle_map.h"
#include "obstacle_test_scene.h"
#include "scoped_threads.h"

namespace fbn::nav {
namespace {

constexpr double kBaseline_m = 0.05;
/// The floor is drawn to this depth (beyond: a uniform backdrop), as a room's walls bound it.
constexpr double kFloorRange_m = 3.5;
constexpr int kRampPx = 10;
constexpr double kNoiseSigma = 2.0;  // grey levels, as the scenes' cameras
/// Of the ramp pixels whose window sees floor only, and floor image 2 shows, at least this fraction
/// go back to the floor. On the rest the floor's residual over the window's 27 samples exceeds
/// max_floor_residual (twice the noise's 2σ²): the sensor noise and the bilinear interpolation of
/// image 2; 84 % were measured.
constexpr double kMinRampCleared = 0.8;

/// The floor's and the boxes' texture, varying along every axis as a carpet does, with periods of
/// at least five pixels up to kFloorRange_m away (along the floor's depth axis x the view is
/// foreshortened to some 12 px/m at 3.5 m): point sampling does not alias, so image 2 is image 1
/// moved, up to the noise.
double Texture(const Eigen::Vector3d& P_W) {
  const double two_pi = 2.0 * std::numbers::pi;
  return 128.0 + 30.0 * std::sin(two_pi * P_W.x() / 0.6 + 1.3 * std::sin(two_pi * P_W.y() / 0.3)) +
         20.0 * std::sin(two_pi * (P_W.y() + 0.6 * P_W.z()) / 0.07) +
         10.0 * std::sin(two_pi * (0.1 * P_W.x() + P_W.y() - P_W.z()) / 0.11);
}

struct View {
  Eigen::Isometry3d X_WC;
  test::SyntheticView geometry;
  cv::Mat image;  ///< CV_8UC1
};

View Render(const PinholeCamera& camera, const Eigen::Isometry3d& X_WC,
            const std::vector<test::AlignedBox>& boxes, cv::RNG& rng) {
  View v{X_WC, test::RayCast(camera, X_WC, boxes, kFloorRange_m), cv::Mat()};
  v.image.create(camera.height_px(), camera.width_px(), CV_8UC1);
  for (int l = 0; l < v.image.rows; ++l) {
    for (int k = 0; k < v.image.cols; ++k) {
      const float z = v.geometry.depth_m.at<float>(l, k);
      double grey = 60.0;  // beyond the floor's range: a uniform backdrop
      if (z != kInvalidDepth_m) {
        const Eigen::Vector3d P_W = X_WC * (z * camera.Normalized(k, l));
        grey = Texture(P_W);
      }
      v.image.at<unsigned char>(l, k) =
          cv::saturate_cast<unsigned char>(grey + rng.gaussian(kNoiseSigma));
    }
  }
  return v;
}

/// The exact flow of view 1 → view 2 (CV_32FC2; NaN where view 1 sees nothing).
cv::Mat ExactFlow(const PinholeCamera& camera, const View& v1, const View& v2) {
  cv::Mat flow(camera.height_px(), camera.width_px(), CV_32FC2,
               cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
  const Eigen::Isometry3d X_C2C1 = v2.X_WC.inverse() * v1.X_WC;
  for (int l = 0; l < flow.rows; ++l) {
    for (int k = 0; k < flow.cols; ++k) {
      const float z = v1.geometry.depth_m.at<float>(l, k);
      if (z == kInvalidDepth_m) continue;
      const Eigen::Vector2d q = camera.Project(X_C2C1 * (z * camera.Normalized(k, l)));
      flow.at<cv::Vec2f>(l, k) =
          cv::Vec2f(static_cast<float>(q.x() - k), static_cast<float>(q.y() - l));
    }
  }
  return flow;
}

/// The pair, the exact flow, and the flow with ramps beside the boxes; `ramp` marks the floor
/// pixels given a ramp, `box` the boxes' pixels, `occluded` the view-1 pixels image 2 does not
/// show.
struct Pair {
  PinholeCamera camera = PinholeCamera::Wat902a();
  View v1, v2;
  Eigen::Isometry3d X_C2C1;
  cv::Mat exact_flow, flow;
  cv::Mat box, ramp, occluded;  ///< CV_8UC1 masks
  /// The ramp pixels the check is meant for: at most 0.8 of the way up their ramp (the check
  /// leaves those above max_own_parallax_fraction to the box), beside a box whose edge there
  /// stands clearly above min_nearest_parallax_fraction (its lowest rows are not checked).
  cv::Mat checkable;
};

Pair MakePair(const std::vector<test::AlignedBox>& boxes) {
  Pair p;
  cv::RNG rng(7);
  const Eigen::Isometry3d X_WC1 = test::CameraPose();
  Eigen::Isometry3d X_WC2 = X_WC1;
  X_WC2.translation() += Eigen::Vector3d(0.0, kBaseline_m, 0.0);  // to the robot's left
  p.v1 = Render(p.camera, X_WC1, boxes, rng);
  p.v2 = Render(p.camera, X_WC2, boxes, rng);
  p.X_C2C1 = X_WC2.inverse() * X_WC1;
  p.exact_flow = ExactFlow(p.camera, p.v1, p.v2);
  p.flow = p.exact_flow.clone();
  const cv::Size size = p.exact_flow.size();
  p.box = cv::Mat::zeros(size, CV_8UC1);
  p.ramp = cv::Mat::zeros(size, CV_8UC1);
  p.occluded = cv::Mat::zeros(size, CV_8UC1);
  p.checkable = cv::Mat::zeros(size, CV_8UC1);
  for (int l = 0; l < size.height; ++l) {
    for (int k = 0; k < size.width; ++k) {
      if (p.v1.geometry.hit[l][k] == test::Hit::kBox) p.box.at<unsigned char>(l, k) = 255;
    }
    // Ramps: floor pixels within kRampPx of a box pixel along the row take a blend of the flows.
    for (int k = 0; k < size.width; ++k) {
      if (!p.box.at<unsigned char>(l, k)) continue;
      for (const int step : {-1, 1}) {
        if (k + step < 0 || k + step >= size.width || p.box.at<unsigned char>(l, k + step))
          continue;
        const cv::Vec2f edge = p.exact_flow.at<cv::Vec2f>(l, k);
        for (int i = 1; i <= kRampPx; ++i) {
          const int kk = k + step * i;
          if (kk < 0 || kk >= size.width || p.v1.geometry.hit[l][kk] != test::Hit::kFloor) break;
          const double t = 1.0 - static_cast<double>(i) / (kRampPx + 1);
          cv::Vec2f& f = p.flow.at<cv::Vec2f>(l, kk);
          const double relative = (edge[0] - f[0]) / std::abs(f[0]);  // sideways: u alone
          f = static_cast<float>(t) * edge + static_cast<float>(1.0 - t) * f;
          p.ramp.at<unsigned char>(l, kk) = 255;
          if (t <= 0.8 && relative >= 0.15) p.checkable.at<unsigned char>(l, kk) = 255;
        }
      }
    }
  }
  // Occluded: the point of a view-1 pixel is hidden in view 2 by something nearer.
  for (int l = 0; l < size.height; ++l) {
    for (int k = 0; k < size.width; ++k) {
      const cv::Vec2f f = p.exact_flow.at<cv::Vec2f>(l, k);
      if (std::isnan(f[0])) continue;
      const int k2 = static_cast<int>(std::lround(k + f[0])),
                l2 = static_cast<int>(std::lround(l + f[1]));
      if (k2 < 0 || l2 < 0 || k2 >= size.width || l2 >= size.height) {
        p.occluded.at<unsigned char>(l, k) = 255;
        continue;
      }
      const Eigen::Vector3d X2 =
          p.X_C2C1 * (p.v1.geometry.depth_m.at<float>(l, k) * p.camera.Normalized(k, l));
      const float seen = p.v2.geometry.depth_m.at<float>(l2, k2);
      if (seen == kInvalidDepth_m || seen < X2.z() - 0.02) p.occluded.at<unsigned char>(l, k) = 255;
    }
  }
  return p;
}

/// Obstacle (1) on the boxes and their ramps, floor (0) elsewhere: the basic map the ramps give.
cv::Mat MapOfBoxesAndRamps(const Pair& p) {
  cv::Mat map(p.box.size(), CV_32FC1, cv::Scalar(0.0f));
  map.setTo(1.0f, p.box | p.ramp);
  return map;
}

cv::Mat FloorFlow(const Pair& p) {
  return FloorPriorFlow(p.camera, FloorPlane::FromCameraPose(p.v1.X_WC), p.X_C2C1);
}

const std::vector<test::AlignedBox> kBoxes = {
    {{1.6, -0.55, 0.0}, {1.9, -0.25, 0.35}},  // 0.35 m tall, right of the axis
    {{2.2, 0.2, 0.0}, {2.5, 0.5, 0.4}},       // 0.4 m tall, left of it
};

TEST(FloorLayerCheck, RampsBesideBoxesGoBackToTheFloorAndTheBoxesStay) {
  const Pair p = MakePair(kBoxes);
  cv::Mat map = MapOfBoxesAndRamps(p);
  const int cleared =
      ClearFloorExplainedObstacles(map, p.v1.image, p.v2.image, p.flow, FloorFlow(p));
  const cv::Mat floor_now = map == 0.0f;
  // The ramp pixels whose window of the check sees floor only, and floor image 2 shows.
  const FloorLayerCheckOptions o;
  cv::Mat not_floor = p.box | p.occluded, near_them;
  cv::dilate(not_floor, near_them,
             cv::Mat::ones(2 * o.window_half_height_px + 1, 2 * o.window_half_width_px + 1, CV_8U));
  const cv::Mat visible_ramp = p.checkable & ~near_them;
  const int ramp_px = cv::countNonZero(visible_ramp);
  const int ramp_cleared = cv::countNonZero(visible_ramp & floor_now);
  const int box_cleared = cv::countNonZero(p.box & floor_now);
  std::printf(
      "ramp pixels (windows on shown floor): %d, cleared %d; box pixels %d, cleared %d; "
      "all %d\n",
      ramp_px, ramp_cleared, cv::countNonZero(p.box), box_cleared, cleared);
  ASSERT_GT(ramp_px, 300);
  EXPECT_GE(ramp_cleared, kMinRampCleared * ramp_px);
  EXPECT_EQ(box_cleared, 0);
  EXPECT_EQ(cleared, cv::countNonZero((p.box | p.ramp) & floor_now));
}

TEST(FloorLayerCheck, ExactFlowLeavesTheBoxesAlone) {
  const Pair p = MakePair(kBoxes);
  cv::Mat map(p.box.size(), CV_32FC1, cv::Scalar(0.0f));
  map.setTo(1.0f, p.box);
  const cv::Mat before = map.clone();
  ClearFloorExplainedObstacles(map, p.v1.image, p.v2.image, p.exact_flow, FloorFlow(p));
  EXPECT_EQ(cv::countNonZero(map != before), 0);
}

// A box 3 cm tall stands below min_nearest_parallax_fraction (0.1 ≈ 4.5 cm at the mount's
// 0.5 m): the check does not touch it or its ramps, whatever the images say.
TEST(FloorLayerCheck, ALowObstacleAndItsRampsAreNotChecked) {
  const Pair p = MakePair({{{1.2, -0.2, 0.0}, {1.3, 0.2, 0.03}}});
  cv::Mat map = MapOfBoxesAndRamps(p);
  ASSERT_GT(cv::countNonZero(p.ramp), 100);
  EXPECT_EQ(ClearFloorExplainedObstacles(map, p.v1.image, p.v2.image, p.flow, FloorFlow(p)), 0);
}

TEST(FloorLayerCheck, AnyThreadCountGivesTheSameBytes) {
  const Pair p = MakePair(kBoxes);
  const cv::Mat floor_flow = FloorFlow(p);
  cv::Mat one = MapOfBoxesAndRamps(p), two = one.clone();
  {
    ScopedThreads threads(1);
    ClearFloorExplainedObstacles(one, p.v1.image, p.v2.image, p.flow, floor_flow);
  }
  {
    ScopedThreads threads(2);
    ClearFloorExplainedObstacles(two, p.v1.image, p.v2.image, p.flow, floor_flow);
  }
  EXPECT_EQ(cv::norm(one, two, cv::NORM_INF), 0.0);
}

// The floor's flow need only be known where the check reads it: computed there alone
// (FloorPriorFlow's `where`), it has the whole image's bytes on those pixels and NaN elsewhere.
TEST(FloorLayerCheck, TheFloorFlowOnAMaskHasTheWholeImagesBytes) {
  const Pair p = MakePair(kBoxes);
  const FloorPlane floor = FloorPlane::FromCameraPose(p.v1.X_WC);
  const cv::Mat whole = FloorPriorFlow(p.camera, floor, p.X_C2C1);
  cv::Mat where = cv::Mat::zeros(p.box.size(), CV_8UC1);
  where(cv::Rect(40, 30, 100, 60)).setTo(255);
  where(cv::Rect(200, 150, 7, 5)).setTo(255);
  const cv::Mat part = FloorPriorFlow(p.camera, floor, p.X_C2C1, kDefaultPriorMaxDepth_m, where);
  int differ = 0, defined_outside = 0;
  for (int l = 0; l < where.rows; ++l) {
    for (int k = 0; k < where.cols; ++k) {
      const cv::Vec2f a = whole.at<cv::Vec2f>(l, k), b = part.at<cv::Vec2f>(l, k);
      if (where.at<unsigned char>(l, k)) {
        differ += std::memcmp(&a, &b, sizeof a) != 0;
      } else {
        defined_outside += !std::isnan(b[0]);
      }
    }
  }
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(defined_outside, 0);
  EXPECT_THROW(FloorPriorFlow(p.camera, floor, p.X_C2C1, kDefaultPriorMaxDepth_m,
                              cv::Mat::zeros(10, 10, CV_8UC1)),
               std::invalid_argument);
}

TEST(FloorLayerCheck, BadInputIsRefused) {
  const Pair p = MakePair(kBoxes);
  const cv::Mat floor_flow = FloorFlow(p);
  cv::Mat map = MapOfBoxesAndRamps(p);
  cv::Mat small(10, 10, CV_32FC1, cv::Scalar(0.0f));
  EXPECT_THROW(ClearFloorExplainedObstacles(small, p.v1.image, p.v2.image, p.flow, floor_flow),
               std::invalid_argument);
  cv::Mat colour;
  cv::merge(std::vector<cv::Mat>{p.v1.image, p.v1.image, p.v1.image}, colour);
  EXPECT_THROW(ClearFloorExplainedObstacles(map, colour, p.v2.image, p.flow, floor_flow),
               std::invalid_argument);
  EXPECT_THROW(ClearFloorExplainedObstacles(map, p.v1.image, p.v2.image, floor_flow.colRange(0, 5),
                                            floor_flow),
               std::invalid_argument);
  FloorLayerCheckOptions bad;
  bad.window_half_height_px = -1;
  bad.max_own_parallax_fraction = 1.5;
  EXPECT_NE(bad.Problems().find("window_half_height_px"), std::string::npos);
  EXPECT_NE(bad.Problems().find("max_own_parallax_fraction"), std::string::npos);
  EXPECT_THROW(ClearFloorExplainedObstacles(map, p.v1.image, p.v2.image, p.flow, floor_flow, bad),
               std::invalid_argument);
  EXPECT_TRUE(FloorLayerCheckOptions().Problems().empty());
}

// FillUniformUnknown: a large uniform unknown region and its rim become obstacle; a small one,
// and unknown pixels with texture, stay unknown; known pixels are not touched.
TEST(FillUniformUnknown, FillsLargeUniformRegionsAndTheirRim) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat map(120, 160, CV_32FC1, cv::Scalar(0.0f));
  cv::Mat larger(map.size(), CV_32FC1, cv::Scalar(1e-3f));  // textured
  const cv::Rect wall(10, 10, 60, 30), rim(9, 9, 62, 32), speck(100, 20, 20, 20),
      textured(100, 70, 40, 40);
  map(rim).setTo(nan);
  larger(wall).setTo(0.0f);
  map(speck).setTo(nan);
  larger(speck).setTo(0.0f);
  map(textured).setTo(nan);
  FillUniformUnknown(map, larger, 1e-5, 1000, 2);
  EXPECT_EQ(cv::countNonZero(map(rim) == 1.0f), rim.area());
  EXPECT_EQ(cv::countNonZero(UnknownMask(map)(speck)), speck.area());
  EXPECT_EQ(cv::countNonZero(UnknownMask(map)(textured)), textured.area());
  EXPECT_EQ(cv::countNonZero(map == 1.0f), rim.area());
  EXPECT_THROW(FillUniformUnknown(map, larger.colRange(0, 10), 1e-5, 1000), std::invalid_argument);
}

// TextureEigenvalue's larger eigenvalue: on the ramp I = g·k the structure tensor is
// diag(g², 0) (intensities on 0…1), so the larger eigenvalue is g² and the smaller 0.
TEST(TextureEigenvalue, TheLargerEigenvalueOfARampIsItsSquaredSlope) {
  constexpr double kSlope = 1.5;  // grey levels per pixel
  cv::Mat image(60, 80, CV_32FC1);
  for (int l = 0; l < image.rows; ++l) {
    for (int k = 0; k < image.cols; ++k)
      image.at<float>(l, k) = static_cast<float>(20.0 + kSlope * k);
  }
  cv::Mat larger;
  const cv::Mat smaller = TextureEigenvalue(image, 2.0, 0.8, &larger);
  const double g = kSlope / 255.0;
  EXPECT_NEAR(larger.at<float>(30, 40), g * g, 1e-6 * g * g + 1e-12);
  EXPECT_NEAR(smaller.at<float>(30, 40), 0.0, 1e-9);
}

}  // namespace
}  // namespace fbn::nav
