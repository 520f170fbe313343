// Enlargement by the robot radius (section 2.4, figure 2.1), measured on the floor: obstacles
// painted on the floor as footprints grow by the radius beside them and towards the robot, the
// same in metres near and far (so more pixels near), thin ones without gaps; unknown does not
// grow; bad input is refused.
#include "nav/obstacle_enlargement.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "nav/floor_plane.h"
#include "nav/obstacle_map.h"
#include "obstacle_test_scene.h"

namespace fbn::nav {
namespace {

constexpr double kRobotRadius_m = 0.17;
/// The bound on the growth, measured on the floor.
constexpr double kGrowthRelTol = 0.20;
constexpr double kMaxDepth_m = 6.0;

/// A footprint on the floor of W: [x_min, x_max] × [y_min, y_max] (x forward, y left).
struct Footprint {
  double x_min, x_max, y_min, y_max;
  double Distance(const Eigen::Vector2d& p) const {
    const double dx = std::max({x_min - p.x(), 0.0, p.x() - x_max});
    const double dy = std::max({y_min - p.y(), 0.0, p.y() - y_max});
    return std::hypot(dx, dy);
  }
  bool Beside(const Eigen::Vector2d& p) const { return p.x() >= x_min && p.x() <= x_max; }
  bool InFront(const Eigen::Vector2d& p) const {
    return p.y() >= y_min && p.y() <= y_max && p.x() < x_min;
  }
};

class EnlargementTest : public ::testing::Test {
 protected:
  /// The floor point of W a pixel sees (eq. 2.3), if its ray meets the floor within kMaxDepth_m.
  std::optional<Eigen::Vector2d> FloorPoint(int k, int l) const {
    const double z = floor_.Depth(camera_.Normalized(k, l));
    if (!(z > 0.0) || z > kMaxDepth_m) return std::nullopt;
    const Eigen::Vector3d p_W = X_WC_ * (z * camera_.Normalized(k, l));
    return Eigen::Vector2d(p_W.x(), p_W.y());
  }
  /// 1 on the footprints, 0 on the rest of the floor, NaN where the ray misses the floor.
  cv::Mat PaintedMap(const std::vector<Footprint>& footprints) const {
    cv::Mat map(camera_.height_px(), camera_.width_px(), CV_32FC1,
                cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    for (int l = 0; l < map.rows; ++l) {
      for (int k = 0; k < map.cols; ++k) {
        const auto p = FloorPoint(k, l);
        if (!p) continue;
        bool inside = false;
        for (const Footprint& f : footprints) inside = inside || f.Distance(*p) == 0.0;
        map.at<float>(l, k) = inside ? 1.0f : 0.0f;
      }
    }
    return map;
  }
  struct Growth {
    double beside_m = 0.0, in_front_m = 0.0, behind_m = 0.0;  ///< farthest enlarged floor point
    double gap_beside_m = std::numeric_limits<double>::infinity();  ///< nearest one left free
    double gap_in_front_m = std::numeric_limits<double>::infinity();
    int beside_px = 0;  ///< enlarged pixels beside the footprint
  };
  /// The growth of one footprint on the floor, over pixels nearer to it than to the others.
  Growth Measure(const cv::Mat& enlarged, const std::vector<Footprint>& all, int which) const {
    Growth g;
    const Footprint& f = all[which];
    for (int l = 0; l < enlarged.rows; ++l) {
      for (int k = 0; k < enlarged.cols; ++k) {
        const auto p = FloorPoint(k, l);
        if (!p) continue;
        const double d = f.Distance(*p);
        bool nearest = true;
        for (const Footprint& other : all) nearest = nearest && other.Distance(*p) >= d;
        if (!nearest || d == 0.0) continue;
        const bool grown = enlarged.at<float>(l, k) >= kDefaultObstacleThreshold;
        if (f.Beside(*p)) {
          if (grown) {
            g.beside_m = std::max(g.beside_m, d);
            ++g.beside_px;
          } else {
            g.gap_beside_m = std::min(g.gap_beside_m, d);
          }
        } else if (f.InFront(*p)) {
          if (grown) g.in_front_m = std::max(g.in_front_m, d);
          if (!grown) g.gap_in_front_m = std::min(g.gap_in_front_m, d);
        } else if (p->x() > f.x_max && grown) {
          g.behind_m = std::max(g.behind_m, d);
        }
      }
    }
    return g;
  }
  void ExpectGrowsByTheRadius(const Growth& g) const {
    const double lo = (1.0 - kGrowthRelTol) * kRobotRadius_m;
    const double hi = (1.0 + kGrowthRelTol) * kRobotRadius_m;
    EXPECT_GE(g.beside_m, lo);
    EXPECT_LE(g.beside_m, hi);
    EXPECT_GE(g.in_front_m, lo);
    EXPECT_LE(g.in_front_m, hi);
    EXPECT_GE(g.gap_beside_m, lo) << "free floor beside the footprint, inside the radius";
    EXPECT_GE(g.gap_in_front_m, lo) << "free floor in front of the footprint, inside the radius";
  }

  PinholeCamera camera_ = PinholeCamera::Wat902a();
  Eigen::Isometry3d X_WC_ = test::CameraPose();
  FloorPlane floor_ = FloorPlane::FromCameraPose(X_WC_);
};

TEST_F(EnlargementTest, GrowsByTheRadiusBesideAndInFrontNotBehind) {
  const std::vector<Footprint> box = {{1.4, 1.7, -0.15, 0.15}};
  const cv::Mat enlarged = EnlargeObstacles(PaintedMap(box), camera_, floor_, kRobotRadius_m);
  ASSERT_EQ(enlarged.type(), CV_32FC1);
  const Growth g = Measure(enlarged, box, 0);
  std::printf("beside %.3f m, in front %.3f m, behind %.3f m (radius %.2f m)\n", g.beside_m,
              g.in_front_m, g.behind_m, kRobotRadius_m);
  ExpectGrowsByTheRadius(g);
  EXPECT_LE(g.behind_m, kGrowthRelTol * kRobotRadius_m) << "the far side is not grown by default";
}

TEST_F(EnlargementTest, ThePapersThreeMovesAndTheFarSide) {
  const std::vector<Footprint> box = {{1.4, 1.7, -0.15, 0.15}};
  EnlargementOptions paper;
  paper.half_disc_moves = 3;
  ExpectGrowsByTheRadius(
      Measure(EnlargeObstacles(PaintedMap(box), camera_, floor_, kRobotRadius_m, paper), box, 0));
  EnlargementOptions far;
  far.grow_far_side = true;
  const Growth g =
      Measure(EnlargeObstacles(PaintedMap(box), camera_, floor_, kRobotRadius_m, far), box, 0);
  ExpectGrowsByTheRadius(g);
  EXPECT_GE(g.behind_m, (1.0 - kGrowthRelTol) * kRobotRadius_m);
  EXPECT_LE(g.behind_m, (1.0 + kGrowthRelTol) * kRobotRadius_m);
}

TEST_F(EnlargementTest, NearObstaclesGrowMorePixelsTheSameMetres) {
  const std::vector<Footprint> boxes = {{0.9, 1.1, 0.25, 0.45}, {2.6, 2.8, -0.55, -0.35}};
  const cv::Mat enlarged = EnlargeObstacles(PaintedMap(boxes), camera_, floor_, kRobotRadius_m);
  const Growth near = Measure(enlarged, boxes, 0), far = Measure(enlarged, boxes, 1);
  std::printf("near: %d px beside, %.3f m; far: %d px beside, %.3f m\n", near.beside_px,
              near.beside_m, far.beside_px, far.beside_m);
  ExpectGrowsByTheRadius(near);
  ExpectGrowsByTheRadius(far);
  // The same metres cover (depth ratio)² more pixels near the robot: at least twice as many.
  EXPECT_GT(near.beside_px, 2 * far.beside_px);
}

TEST_F(EnlargementTest, ARolledCameraGrowsTheSame) {
  // With roll the lateral moves' flow leaves the image rows: the general sweep, not the per-row
  // range maximum, does them.
  constexpr double kRoll_rad = 0.1;
  X_WC_.linear() = X_WC_.linear() * Eigen::AngleAxisd(kRoll_rad, Eigen::Vector3d::UnitZ()).matrix();
  floor_ = FloorPlane::FromCameraPose(X_WC_);
  const std::vector<Footprint> box = {{1.4, 1.7, -0.15, 0.15}};
  ExpectGrowsByTheRadius(
      Measure(EnlargeObstacles(PaintedMap(box), camera_, floor_, kRobotRadius_m), box, 0));
}

TEST_F(EnlargementTest, AThinObstacleGrowsWithoutGaps) {
  // 2 cm deep, like the whiteboard marker: a single warp by the radius would leave a gap.
  const std::vector<Footprint> marker = {{1.50, 1.52, -0.06, 0.06}};
  const Growth g =
      Measure(EnlargeObstacles(PaintedMap(marker), camera_, floor_, kRobotRadius_m), marker, 0);
  ExpectGrowsByTheRadius(g);
}

TEST_F(EnlargementTest, UnknownDoesNotGrowButIsCoveredByObstacles) {
  const std::vector<Footprint> box = {{1.4, 1.7, -0.15, 0.15}};
  cv::Mat map = PaintedMap(box);
  // An unknown block far from the box; later one beside it, where the box grows.
  const cv::Rect lone(20, 200, 12, 12);
  map(lone).setTo(std::numeric_limits<float>::quiet_NaN());
  const cv::Mat before = EnlargeObstacles(map, camera_, floor_, kRobotRadius_m);
  cv::Rect beside;  // the first free pixels left of the box on its middle row that grew
  for (int l = 0; l < map.rows && beside.area() == 0; ++l) {
    for (int k = 0; k + 1 < map.cols; ++k) {
      if (map.at<float>(l, k) == 0.0f && map.at<float>(l, k + 1) == 1.0f &&
          before.at<float>(l, k) >= kDefaultObstacleThreshold) {
        beside = cv::Rect(k - 2, l, 3, 1);
        break;
      }
    }
  }
  ASSERT_GT(beside.area(), 0);
  map(beside).setTo(std::numeric_limits<float>::quiet_NaN());
  const cv::Mat enlarged = EnlargeObstacles(map, camera_, floor_, kRobotRadius_m);
  EXPECT_EQ(cv::countNonZero(UnknownMask(enlarged)(lone)), lone.area());
  EXPECT_EQ(cv::countNonZero(ObstacleMask(enlarged)(beside)), beside.area());
  // Around the lone block the floor stays free: unknown is not an obstacle to grow.
  const cv::Rect ring(lone.x - 4, lone.y - 4, lone.width + 8, lone.height + 8);
  EXPECT_EQ(cv::countNonZero(ObstacleMask(enlarged)(ring)), 0);
}

TEST_F(EnlargementTest, BadInputIsRefused) {
  const cv::Mat map(camera_.height_px(), camera_.width_px(), CV_32FC1, cv::Scalar(0.0f));
  EXPECT_THROW(EnlargeObstacles(cv::Mat(), camera_, floor_, kRobotRadius_m), std::invalid_argument);
  cv::Mat as_double;
  map.convertTo(as_double, CV_64F);
  EXPECT_THROW(EnlargeObstacles(as_double, camera_, floor_, kRobotRadius_m), std::invalid_argument);
  EXPECT_THROW(
      EnlargeObstacles(map(cv::Rect(0, 0, 10, 10)).clone(), camera_, floor_, kRobotRadius_m),
      std::invalid_argument);
  EXPECT_THROW(EnlargeObstacles(map, camera_, floor_, 0.0), std::invalid_argument);
  EXPECT_THROW(EnlargeObstacles(map, camera_, floor_, std::nan("")), std::invalid_argument);
  // Looking straight down: no forward direction.
  const FloorPlane below(Eigen::Vector3d(0.0, 0.0, -1.0), Eigen::Vector3d(0.0, 0.0, 0.5));
  EXPECT_THROW(EnlargeObstacles(map, camera_, below, kRobotRadius_m), std::invalid_argument);
  EnlargementOptions o;
  o.half_disc_moves = 2;
  o.sweep_step_px = 0.0;
  o.max_floor_depth_m = -1.0;
  const std::string problems = o.Problems();
  for (const char* name : {"half_disc_moves", "sweep_step_px", "max_floor_depth_m"}) {
    EXPECT_NE(problems.find(name), std::string::npos) << name << " in:\n" << problems;
  }
  EXPECT_THROW(EnlargeObstacles(map, camera_, floor_, kRobotRadius_m, o), std::invalid_argument);
  EXPECT_TRUE(EnlargementOptions{}.Problems().empty());
}

}  // namespace
}  // namespace fbn::nav
