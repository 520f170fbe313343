// Enlargement by the robot radius (section 2.4, figure 2.1) on rendered scenes, measured on the
// floor: the basic and the enlarged obstacle masks are mapped back to floor points with eq. 2.3,
// and the reach of the enlarged mask beyond the basic one, beside and in front of each box, is
// compared with the robot radius (the issue: ±20 %).
//
// Reference: the floor points (eq. 2.3) of the basic mask's pixels. The map treats what it sees
// as lying on the floor, so this is the box's footprint in front of its base line and, behind
// it, the footprint widened by the faces' projection; enlargement is to grow that by the radius.
// Beside: floor points level with the box (x between its front and back faces). In front: floor
// points between its side lines, nearer than its front face. Growth = the largest distance from
// the reference of an enlarged floor point there; gap = the smallest distance of a floor point
// there left free. Both must lie in [0.8, 1.2]·radius.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "nav/obstacle_enlargement.h"
#include "nav/obstacle_map.h"
#include "obstacle_test_pairs.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "test_scenes.h"

namespace fbn::sim {
namespace {

using test::ObstaclePair;

constexpr double kGrowthRelTol = 0.20;
constexpr double kBesideStrip_m = 0.02;
/// Floor points farther than this from a box are left out of its measure (they may lie in
/// another obstacle's growth); it leaves room to see an overgrowth past 1.2·radius.
constexpr double kMeasureWindowRadii = 2.0;
/// Floor points farther than this are not measured (the range).
constexpr double kRange_m = 3.0;

struct Growth {
  double beside_m = 0.0, in_front_m = 0.0;
  double gap_beside_m = std::numeric_limits<double>::infinity();
  double gap_in_front_m = std::numeric_limits<double>::infinity();
  int beside_px = 0;
};

/// An unrotated box's footprint on the floor of W.
struct Footprint {
  double x_min, x_max, y_min, y_max;
  double Distance(const Eigen::Vector2d& p) const {
    return std::hypot(std::max({x_min - p.x(), 0.0, p.x() - x_max}),
                      std::max({y_min - p.y(), 0.0, p.y() - y_max}));
  }
};

/// The floor point of W (eq. 2.3) of every pixel whose ray meets the floor within kRange_m.
std::vector<std::vector<std::optional<Eigen::Vector2d>>> FloorPoints(const ObstaclePair& pair) {
  const nav::FloorPlane floor = pair.floor();
  std::vector<std::vector<std::optional<Eigen::Vector2d>>> points(
      pair.camera.height_px(), std::vector<std::optional<Eigen::Vector2d>>(pair.camera.width_px()));
  for (int l = 0; l < pair.camera.height_px(); ++l) {
    for (int k = 0; k < pair.camera.width_px(); ++k) {
      const Eigen::Vector3d p_C = pair.camera.Normalized(k, l);
      const double z = floor.Depth(p_C);
      if (!(z > 0.0) || z > kRange_m) continue;
      const Eigen::Vector3d p_W = pair.before.X_WC * (z * p_C);
      points[l][k] = Eigen::Vector2d(p_W.x(), p_W.y());
    }
  }
  return points;
}

/// The growth of box `which` (an unrotated box of the scene), over floor pixels of view 1
/// nearer to its footprint than to any other and within kMeasureWindowRadii·radius of it.
Growth Measure(const cv::Mat& basic, const cv::Mat& enlarged, const ObstaclePair& pair,
               std::size_t which) {
  const double window_m = kMeasureWindowRadii * pair.scene.robot.radius_m;
  std::vector<Footprint> boxes;
  for (const ObstacleSpec& o : pair.scene.obstacles) {
    boxes.push_back({o.position_W.x() - o.size_m.x() / 2, o.position_W.x() + o.size_m.x() / 2,
                     o.position_W.y() - o.size_m.y() / 2, o.position_W.y() + o.size_m.y() / 2});
  }
  const Footprint& box = boxes.at(which);
  const auto points = FloorPoints(pair);
  auto nearest_to_box = [&](const Eigen::Vector2d& p) {
    const double d = box.Distance(p);
    if (d > window_m) return false;
    for (const Footprint& other : boxes) {
      if (other.Distance(p) < d) return false;
    }
    return true;
  };
  std::vector<Eigen::Vector2d> reference;
  for (int l = 0; l < basic.rows; ++l) {
    for (int k = 0; k < basic.cols; ++k) {
      if (points[l][k] && basic.at<float>(l, k) >= nav::kDefaultObstacleThreshold &&
          nearest_to_box(*points[l][k])) {
        reference.push_back(*points[l][k]);
      }
    }
  }
  Growth g;
  if (reference.empty()) return g;
  for (int l = 0; l < enlarged.rows; ++l) {
    for (int k = 0; k < enlarged.cols; ++k) {
      const auto& p = points[l][k];
      if (!p || pair.before.labels.at<unsigned char>(l, k) != kLabelFloor) continue;
      if (basic.at<float>(l, k) >= nav::kDefaultObstacleThreshold || !nearest_to_box(*p)) continue;
      const bool beside = p->x() >= box.x_min && p->x() <= box.x_max;
      const bool in_front = p->y() >= box.y_min && p->y() <= box.y_max && p->x() < box.x_min;
      if (!beside && !in_front) continue;
      double d = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector2d& q : reference) d = std::min(d, (*p - q).norm());
      const bool grown = enlarged.at<float>(l, k) >= nav::kDefaultObstacleThreshold;
      if (beside) {
        if (grown) {
          g.beside_m = std::max(g.beside_m, d);
          ++g.beside_px;
        } else {
          g.gap_beside_m = std::min(g.gap_beside_m, d);
        }
      } else if (grown) {
        g.in_front_m = std::max(g.in_front_m, d);
      } else {
        g.gap_in_front_m = std::min(g.gap_in_front_m, d);
      }
    }
  }
  return g;
}

void Print(const char* what, const Growth& g, double radius_m) {
  std::printf(
      "%-34s growth beside %.3f m (first gap %.3f m, %d px), in front %.3f m (first gap %.3f m); "
      "radius %.2f m\n",
      what, g.beside_m, g.gap_beside_m, g.beside_px, g.in_front_m, g.gap_in_front_m, radius_m);
}

void ExpectGrowsByTheRadius(const Growth& g, double radius_m) {
  const double lo = (1.0 - kGrowthRelTol) * radius_m, hi = (1.0 + kGrowthRelTol) * radius_m;
  EXPECT_GE(g.beside_m, lo);
  EXPECT_LE(g.beside_m, hi);
  EXPECT_GE(g.gap_beside_m, lo);
  EXPECT_GE(g.in_front_m, lo);
  EXPECT_LE(g.in_front_m, hi);
  EXPECT_GE(g.gap_in_front_m, lo);
}

struct Maps {
  cv::Mat basic, enlarged;
};

Maps Enlarged(const ObstaclePair& pair, const cv::Mat& depth_m,
              const nav::ObstacleMapOptions& options, const std::string& name) {
  Maps maps;
  maps.basic = nav::BasicObstacleMap(depth_m, pair.camera, pair.floor(), options);
  maps.enlarged =
      nav::EnlargeObstacles(maps.basic, pair.camera, pair.floor(), pair.scene.robot.radius_m);
  test::MaybeWriteMapPng(maps.basic, name + "_basic");
  test::MaybeWriteMapPng(maps.enlarged, name + "_enlarged");
  return maps;
}

Growth Measure(const Maps& maps, const ObstaclePair& pair, std::size_t which) {
  return Measure(maps.basic, maps.enlarged, pair, which);
}

TEST(EnlargementOnScene, SingleBoxGrowsByTheRadiusOnTheFloor) {
  const ObstaclePair pair = test::RenderSidewaysPair(test::LibraryScene("single_box"));
  ASSERT_EQ(pair.scene.obstacles.size(), 1u);
  ASSERT_EQ(pair.scene.obstacles[0].yaw_rad, 0.0);
  const double r = pair.scene.robot.radius_m;
  const Growth gt = Measure(Enlarged(pair, pair.before.depth_m,
                                     nav::ObstacleMapOptions::ForExactDepth(), "single_box_gt"),
                            pair, 0);
  Print("single_box, GT depth:", gt, r);
  ExpectGrowsByTheRadius(gt, r);
  const Growth est = Measure(Enlarged(pair, pair.estimated.depth_m, {}, "single_box_est"), pair, 0);
  Print("single_box, estimated depth:", est, r);
}

TEST(EnlargementOnScene, NearAndFarBoxesGrowTheSameMetresNotTheSamePixels) {
  // single_box's room, lights and robot; two boxes 1.1 m and 2.5 m ahead of the robot.
  Scene scene = test::LibraryScene("single_box");
  const Eigen::Vector2d start(scene.robot.start.x_m, scene.robot.start.y_m);
  ASSERT_EQ(scene.robot.start.yaw_rad, 0.0);
  scene.obstacles = {test::Box(1, start + Eigen::Vector2d(1.1, 0.35), 0.0, {0.3, 0.3, 0.3}),
                     test::Box(2, start + Eigen::Vector2d(2.5, -0.45), 0.0, {0.3, 0.3, 0.3})};
  const ObstaclePair pair = test::RenderSidewaysPair(scene);
  const double r = pair.scene.robot.radius_m;
  const Maps gt =
      Enlarged(pair, pair.before.depth_m, nav::ObstacleMapOptions::ForExactDepth(), "near_far_gt");
  const Growth near = Measure(gt, pair, 0), far = Measure(gt, pair, 1);
  Print("near box (1.1 m), GT depth:", near, r);
  Print("far box (2.5 m), GT depth:", far, r);
  ExpectGrowsByTheRadius(near, r);
  ExpectGrowsByTheRadius(far, r);
  // The same floor beside each box covers many more pixels near the robot.
  EXPECT_GT(near.beside_px, 2 * far.beside_px);
  const Maps est = Enlarged(pair, pair.estimated.depth_m, {}, "near_far_est");
  Print("near box (1.1 m), estimated depth:", Measure(est, pair, 0), r);
  Print("far box (2.5 m), estimated depth:", Measure(est, pair, 1), r);
}

}  // namespace
}  // namespace fbn::sim
