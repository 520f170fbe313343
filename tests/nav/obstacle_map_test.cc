// The basic obstacle map (section 2.4) on closed-form depth: the bare floor is free, the faces
// and the top of a box are obstacles, invalid depth is unknown, bad input is refused.
#include "nav/obstacle_map.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "nav/floor_plane.h"
#include "obstacle_test_scene.h"

namespace fbn::nav {
namespace {

using test::AlignedBox;
using test::Hit;

constexpr double kMaxDepth_m = 6.0;
/// Pixels this close (Chebyshev) to another surface or face see it through the derivative
/// stencil (ObstacleMapOptions::derivative_step_px).
constexpr int kEdgeBand_px = ObstacleMapOptions{}.derivative_step_px;
/// The rows ObstacleMapOptions leaves unknown at the bottom.
constexpr int kBottomRows = ObstacleMapOptions{}.unknown_bottom_rows;
/// On exact depth, the floor and the obstacles must come out clean, not just past ½.
constexpr double kMaxFloorLikeness = 0.01;
constexpr double kMinObstacleLikeness = 0.99;

/// True when a pixel within kEdgeBand_px sees another surface (with_faces: or another face of
/// the same box).
bool NearOtherSurface(const test::SyntheticView& view, int k, int l, bool with_faces = true) {
  if (l >= view.depth_m.rows - kBottomRows) return true;
  for (int j = l - kEdgeBand_px; j <= l + kEdgeBand_px; ++j) {
    for (int i = k - kEdgeBand_px; i <= k + kEdgeBand_px; ++i) {
      if (j < 0 || i < 0 || j >= view.depth_m.rows || i >= view.depth_m.cols) continue;
      if (view.hit[j][i] != view.hit[l][k] || view.box[j][i] != view.box[l][k]) return true;
      if (with_faces && view.face[j][i] != view.face[l][k]) return true;
    }
  }
  return false;
}

class ObstacleMapTest : public ::testing::Test {
 protected:
  PinholeCamera camera_ = PinholeCamera::Wat902a();
  Eigen::Isometry3d X_WC_ = test::CameraPose();
  FloorPlane floor_ = FloorPlane::FromCameraPose(X_WC_);
};

TEST_F(ObstacleMapTest, BareFloorIsFreeAndBeyondTheHorizonUnknown) {
  const test::SyntheticView view = test::RayCast(camera_, X_WC_, {}, kMaxDepth_m);
  const cv::Mat map = BasicObstacleMap(view.depth_m, camera_, floor_);
  ASSERT_EQ(map.type(), CV_32FC1);
  int floor_px = 0, none_px = 0;
  for (int l = 0; l < map.rows; ++l) {
    for (int k = 0; k < map.cols; ++k) {
      const float v = map.at<float>(l, k);
      if (l >= map.rows - kBottomRows) {
        EXPECT_TRUE(std::isnan(v)) << "the bottom rows are unknown: " << k << "," << l;
      } else if (view.hit[l][k] == Hit::kNone) {
        ++none_px;
        EXPECT_TRUE(std::isnan(v)) << k << "," << l;
      } else {
        ++floor_px;
        ASSERT_FALSE(std::isnan(v)) << k << "," << l;
        EXPECT_LE(v, kMaxFloorLikeness) << k << "," << l;
      }
    }
  }
  EXPECT_GT(floor_px, map.rows * map.cols / 2);
  EXPECT_GT(none_px, 0) << "the view should reach beyond kMaxDepth_m";
}

TEST_F(ObstacleMapTest, BoxFacesAndTopAreObstacles) {
  // 6 cm tall and 40 cm tall boxes; the low one's top is horizontal, 6 cm up: only the height
  // tells it from the floor.
  const std::vector<AlignedBox> boxes = {
      {{1.0, -0.5, 0.0}, {1.3, -0.1, 0.06}},
      {{1.6, 0.1, 0.0}, {1.9, 0.5, 0.40}},
  };
  const test::SyntheticView view = test::RayCast(camera_, X_WC_, boxes, kMaxDepth_m);
  const cv::Mat map = BasicObstacleMap(view.depth_m, camera_, floor_);
  int scored_box_px[2] = {0, 0}, scored_floor_px = 0;
  for (int l = 0; l < map.rows; ++l) {
    for (int k = 0; k < map.cols; ++k) {
      if (view.hit[l][k] == Hit::kNone) continue;
      const float v = map.at<float>(l, k);
      // Face creases mix normals, but every box pixel away from the floor is still detected.
      if (view.hit[l][k] == Hit::kBox && !NearOtherSurface(view, k, l, false)) {
        EXPECT_GE(v, kDefaultObstacleThreshold)
            << "box " << view.box[l][k] << " at " << k << "," << l;
      }
      if (NearOtherSurface(view, k, l)) continue;
      if (view.hit[l][k] == Hit::kBox) {
        ++scored_box_px[view.box[l][k]];
        EXPECT_GE(v, kMinObstacleLikeness) << "box " << view.box[l][k] << " at " << k << "," << l;
      } else {
        ++scored_floor_px;
        EXPECT_LE(v, kMaxFloorLikeness) << k << "," << l;
      }
    }
  }
  EXPECT_GT(scored_box_px[0], 50);
  EXPECT_GT(scored_box_px[1], 500);
  EXPECT_GT(scored_floor_px, 10000);
}

TEST_F(ObstacleMapTest, WithoutTheHeightTermABoxTopIsFloor) {
  // The paper's normal test alone: a horizontal top has the floor's normal.
  const std::vector<AlignedBox> boxes = {{{1.0, -0.3, 0.0}, {1.6, 0.3, 0.10}}};
  const test::SyntheticView view = test::RayCast(camera_, X_WC_, boxes, kMaxDepth_m);
  ObstacleMapOptions normal_only;
  normal_only.height_free_m = 10.0;
  normal_only.height_obstacle_m = 11.0;
  const cv::Mat with_height = BasicObstacleMap(view.depth_m, camera_, floor_);
  const cv::Mat without = BasicObstacleMap(view.depth_m, camera_, floor_, normal_only);
  const Eigen::Vector3d c = X_WC_.translation();
  int top_px = 0;
  for (int l = 0; l < view.depth_m.rows; ++l) {
    for (int k = 0; k < view.depth_m.cols; ++k) {
      if (view.hit[l][k] != Hit::kBox || NearOtherSurface(view, k, l)) continue;
      const double z = view.depth_m.at<float>(l, k);
      const Eigen::Vector3d p_W = c + z * (X_WC_.linear() * camera_.Normalized(k, l));
      if (std::abs(p_W.z() - boxes[0].max_W.z()) > 1e-6) continue;  // the top face only
      ++top_px;
      EXPECT_GE(with_height.at<float>(l, k), kMinObstacleLikeness);
      EXPECT_LE(without.at<float>(l, k), kMaxFloorLikeness);
    }
  }
  EXPECT_GT(top_px, 100);
}

TEST_F(ObstacleMapTest, InvalidDepthIsUnknownAndItsNeighboursAreNot) {
  test::SyntheticView view = test::RayCast(camera_, X_WC_, {}, kMaxDepth_m);
  const cv::Rect hole(150, 150, 10, 10);
  view.depth_m(hole).setTo(kInvalidDepth_m);
  const cv::Mat map = BasicObstacleMap(view.depth_m, camera_, floor_);
  for (int l = hole.y - 1; l <= hole.br().y; ++l) {
    for (int k = hole.x - 1; k <= hole.br().x; ++k) {
      const bool inside = hole.contains(cv::Point(k, l));
      EXPECT_EQ(std::isnan(map.at<float>(l, k)), inside) << k << "," << l;
      if (!inside) {
        EXPECT_LE(map.at<float>(l, k), kMaxFloorLikeness) << k << "," << l;
      }
    }
  }
  const cv::Mat unknown = UnknownMask(map);
  EXPECT_EQ(cv::countNonZero(unknown(hole)), hole.area());
  EXPECT_EQ(cv::countNonZero(ObstacleMask(map)(hole)), 0);
}

TEST_F(ObstacleMapTest, UnknownInsideAnObstacleOutlineIsFilled) {
  // A textureless box: flow gives no depth inside its faces, only along its outline.
  const std::vector<AlignedBox> boxes = {{{1.2, -0.3, 0.0}, {1.5, 0.3, 0.30}}};
  test::SyntheticView view = test::RayCast(camera_, X_WC_, boxes, kMaxDepth_m);
  constexpr int kOutline_px = 6;
  int hidden_px = 0;
  for (int l = 0; l < view.depth_m.rows; ++l) {
    for (int k = 0; k < view.depth_m.cols; ++k) {
      if (view.hit[l][k] != Hit::kBox) continue;
      bool interior = true;
      for (int j = l - kOutline_px; j <= l + kOutline_px && interior; ++j) {
        for (int i = k - kOutline_px; i <= k + kOutline_px && interior; ++i) {
          interior = j >= 0 && i >= 0 && j < view.depth_m.rows && i < view.depth_m.cols &&
                     view.hit[j][i] == Hit::kBox;
        }
      }
      if (!interior) continue;
      view.depth_m.at<float>(l, k) = kInvalidDepth_m;
      ++hidden_px;
    }
  }
  ASSERT_GT(hidden_px, 500);
  const cv::Mat filled = BasicObstacleMap(view.depth_m, camera_, floor_);
  ObstacleMapOptions no_fill;
  no_fill.fill_unknown_min_obstacle_fraction = 2.0;
  const cv::Mat unfilled = BasicObstacleMap(view.depth_m, camera_, floor_, no_fill);
  for (int l = 0; l < view.depth_m.rows; ++l) {
    for (int k = 0; k < view.depth_m.cols; ++k) {
      if (view.hit[l][k] != Hit::kBox || view.depth_m.at<float>(l, k) != kInvalidDepth_m) continue;
      EXPECT_GE(filled.at<float>(l, k), kMinObstacleLikeness) << k << "," << l;
      EXPECT_TRUE(std::isnan(unfilled.at<float>(l, k))) << k << "," << l;
    }
  }
}

TEST_F(ObstacleMapTest, AStepDownIsAnObstacle) {
  // The floor beyond x = 1.5 m lies 10 cm lower: |h| counts, a drop blocks like a step.
  test::SyntheticView view = test::RayCast(camera_, X_WC_, {}, kMaxDepth_m);
  const Eigen::Vector3d c = X_WC_.translation();
  constexpr double kDropEdge_m = 1.5, kDrop_m = 0.10;
  int lower_px = 0;
  for (int l = 0; l < view.depth_m.rows; ++l) {
    for (int k = 0; k < view.depth_m.cols; ++k) {
      const Eigen::Vector3d d = X_WC_.linear() * camera_.Normalized(k, l);
      if (!(d.z() < 0.0) || c.x() - c.z() / d.z() * d.x() < kDropEdge_m) continue;
      const double t = (-kDrop_m - c.z()) / d.z();  // the ray passes the edge: the lower floor
      view.depth_m.at<float>(l, k) = t <= kMaxDepth_m ? static_cast<float>(t) : kInvalidDepth_m;
      view.hit[l][k] = t <= kMaxDepth_m ? Hit::kBox : Hit::kNone;
      if (t <= kMaxDepth_m) ++lower_px;
    }
  }
  ASSERT_GT(lower_px, 1000);
  const cv::Mat map = BasicObstacleMap(view.depth_m, camera_, floor_);
  for (int l = 0; l < view.depth_m.rows; ++l) {
    for (int k = 0; k < view.depth_m.cols; ++k) {
      if (view.hit[l][k] != Hit::kBox || NearOtherSurface(view, k, l)) continue;
      EXPECT_GE(map.at<float>(l, k), kMinObstacleLikeness) << k << "," << l;
    }
  }
}

TEST_F(ObstacleMapTest, BadInputIsRefused) {
  const cv::Mat good = floor_.DepthMap(camera_, kMaxDepth_m);
  EXPECT_THROW(BasicObstacleMap(cv::Mat(), camera_, floor_), std::invalid_argument);
  cv::Mat as_double;
  good.convertTo(as_double, CV_64F);
  EXPECT_THROW(BasicObstacleMap(as_double, camera_, floor_), std::invalid_argument);
  EXPECT_THROW(BasicObstacleMap(good(cv::Rect(0, 0, 100, 100)).clone(), camera_, floor_),
               std::invalid_argument);
  EXPECT_THROW(ObstacleMask(as_double), std::invalid_argument);
  EXPECT_THROW(UnknownMask(cv::Mat()), std::invalid_argument);
}

TEST(ObstacleMapOptionsTest, ProblemsNameEveryBadField) {
  EXPECT_TRUE(ObstacleMapOptions{}.Problems().empty());
  ObstacleMapOptions o;
  o.depth_median_px = 4;
  o.derivative_step_px = 0;
  o.slope_obstacle_rad = o.slope_free_rad;
  o.height_free_m = -1.0;
  o.fill_unknown_min_obstacle_fraction = -1.0;
  o.unknown_bottom_rows = -1;
  o.height_tolerance_per_m = std::nan("");
  o.max_depth_m = 0.0;
  const std::string problems = o.Problems();
  for (const char* name : {"depth_median_px", "derivative_step_px", "slope_obstacle_rad",
                           "height_free_m", "fill_unknown_min_obstacle_fraction",
                           "unknown_bottom_rows", "height_tolerance_per_m", "max_depth_m"}) {
    EXPECT_NE(problems.find(name), std::string::npos) << name << " in:\n" << problems;
  }
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  const PinholeCamera camera = PinholeCamera::Wat902a();
  const FloorPlane floor = FloorPlane::FromCameraPose(test::CameraPose());
  EXPECT_THROW(BasicObstacleMap(floor.DepthMap(camera, kMaxDepth_m), camera, floor, o),
               std::invalid_argument);
}

}  // namespace
}  // namespace fbn::nav
