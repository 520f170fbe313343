#include "sim/occupancy_grid.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "sim/scene_geometry.h"

namespace fbn::sim {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr double kResolution_m = 0.01;
constexpr double kTightTol = 1e-12;

/// Cells are occupied by their centres, so a region's cell count × res² differs from its area
/// by at most the cells its boundary crosses: |count·res² − area| ≤ perimeter · res (a
/// boundary of length P crosses at most P/res + 4 cells of area res² each; half of them count).
double AreaTolerance_m2(double perimeter_m, double resolution_m) {
  return perimeter_m * resolution_m;
}

double OccupiedArea_m2(const OccupancyGrid& grid) {
  return cv::countNonZero(grid.occupied) * grid.resolution_m * grid.resolution_m;
}

/// An open 4 × 4 m floor with the given obstacles.
Scene OpenFloor(std::vector<ObstacleSpec> obstacles) {
  Scene scene;
  scene.room.size_x_m = 4.0;
  scene.room.size_y_m = 4.0;
  scene.room.walls.reset();
  scene.obstacles = std::move(obstacles);
  return scene;
}

ObstacleSpec Box(Eigen::Vector2d centre, double size_x_m, double size_y_m, double yaw_deg) {
  ObstacleSpec o;
  o.shape = ShapeType::kBox;
  o.position_W = centre;
  o.size_m = Eigen::Vector3d(size_x_m, size_y_m, 0.3);
  o.yaw_rad = yaw_deg * kRadPerDeg;
  return o;
}

ObstacleSpec Cylinder(Eigen::Vector2d centre, double radius_m, double length_m, bool lying,
                      double yaw_deg = 0.0) {
  ObstacleSpec o;
  o.shape = ShapeType::kCylinder;
  o.position_W = centre;
  o.radius_m = radius_m;
  o.length_m = length_m;
  o.lying = lying;
  o.yaw_rad = yaw_deg * kRadPerDeg;
  return o;
}

TEST(OccupancyGrid, LayoutCoversTheRoomWithRowZeroAtPlusY) {
  const OccupancyGrid grid = MakeOccupancyGrid(OpenFloor({}), kResolution_m);
  EXPECT_EQ(grid.cols(), 400);
  EXPECT_EQ(grid.rows(), 400);
  EXPECT_EQ(grid.occupied.type(), CV_8UC1);
  EXPECT_DOUBLE_EQ(grid.x_min_m, -2.0);
  EXPECT_DOUBLE_EQ(grid.y_max_m, 2.0);
  EXPECT_EQ(cv::countNonZero(grid.occupied), 0) << "an open floor without obstacles is free";
  EXPECT_TRUE(grid.CellCentre_W(0, 0).isApprox(Eigen::Vector2d(-1.995, 1.995), kTightTol));
  EXPECT_EQ(grid.CellOf({-1.999, 1.999}), Eigen::Vector2i(0, 0));
  EXPECT_EQ(grid.CellOf({1.999, -1.999}), Eigen::Vector2i(399, 399));
  EXPECT_FALSE(grid.Contains(grid.CellOf({2.5, 0.0})));
  for (int col : {0, 17, 399}) {
    for (int row : {0, 230, 399}) {
      EXPECT_EQ(grid.CellOf(grid.CellCentre_W(col, row)), Eigen::Vector2i(col, row));
    }
  }
}

TEST(OccupancyGrid, BoxInTheUpperRightQuadrantAppearsUpperRight) {
  const OccupancyGrid grid =
      MakeOccupancyGrid(OpenFloor({Box({1.0, 1.0}, 0.2, 0.2, 0.0)}), kResolution_m);
  EXPECT_TRUE(grid.IsOccupied(grid.CellOf({1.0, 1.0})));
  EXPECT_FALSE(grid.IsOccupied(grid.CellOf({-1.0, 1.0})));
  EXPECT_FALSE(grid.IsOccupied(grid.CellOf({1.0, -1.0})));
  const Eigen::Vector2i cell = grid.CellOf({1.0, 1.0});
  EXPECT_GT(cell.x(), grid.cols() / 2);
  EXPECT_LT(cell.y(), grid.rows() / 2) << "row 0 is the +y edge";
}

TEST(OccupancyGrid, BoxAreaMatchesItsClosedForm) {
  const double a = 0.63, b = 0.37;
  const OccupancyGrid grid =
      MakeOccupancyGrid(OpenFloor({Box({0.123, -0.456}, a, b, 0.0)}), kResolution_m);
  EXPECT_NEAR(OccupiedArea_m2(grid), a * b, AreaTolerance_m2(2 * (a + b), kResolution_m));
}

TEST(OccupancyGrid, RotatedBoxKeepsItsAreaAndTurnsCounterClockwise) {
  const double a = 0.8, b = 0.2;
  for (double yaw_deg : {15.0, 30.0, 45.0, 60.0, 90.0, 137.0}) {
    SCOPED_TRACE(yaw_deg);
    const ObstacleSpec box = Box({0.0, 0.0}, a, b, yaw_deg);
    const OccupancyGrid grid = MakeOccupancyGrid(OpenFloor({box}), kResolution_m);
    EXPECT_NEAR(OccupiedArea_m2(grid), a * b, AreaTolerance_m2(2 * (a + b), kResolution_m));
    // A point near the end of the long axis, turned by yaw (CCW), is occupied; the same point
    // turned the other way is not.
    const double reach_m = 0.45 * a;
    const double yaw_rad = yaw_deg * kRadPerDeg;
    const Eigen::Vector2d along(reach_m * std::cos(yaw_rad), reach_m * std::sin(yaw_rad));
    const Eigen::Vector2d mirrored(along.x(), -along.y());
    EXPECT_TRUE(grid.IsOccupied(grid.CellOf(along)));
    if (std::abs(std::sin(2.0 * yaw_rad)) > 0.5) {
      EXPECT_FALSE(grid.IsOccupied(grid.CellOf(mirrored)));
    }
  }
}

TEST(OccupancyGrid, CylinderAndSphereDiscsAndLyingCylinderRectangle) {
  const double r = 0.23;
  ObstacleSpec sphere;
  sphere.shape = ShapeType::kSphere;
  sphere.radius_m = r;
  const double disc_m2 = std::numbers::pi * r * r;
  const double disc_tol_m2 = AreaTolerance_m2(2 * std::numbers::pi * r, kResolution_m);
  EXPECT_NEAR(OccupiedArea_m2(MakeOccupancyGrid(OpenFloor({sphere}), kResolution_m)), disc_m2,
              disc_tol_m2);
  EXPECT_NEAR(OccupiedArea_m2(MakeOccupancyGrid(OpenFloor({Cylinder({0.3, 0.2}, r, 0.5, false)}),
                                                kResolution_m)),
              disc_m2, disc_tol_m2);

  const double length_m = 0.7;
  const OccupancyGrid lying = MakeOccupancyGrid(
      OpenFloor({Cylinder({0.0, 0.0}, 0.05, length_m, true, 90.0)}), kResolution_m);
  EXPECT_NEAR(OccupiedArea_m2(lying), length_m * 0.1,
              AreaTolerance_m2(2 * (length_m + 0.1), kResolution_m));
  EXPECT_TRUE(lying.IsOccupied(lying.CellOf({0.0, 0.3}))) << "yaw 90°: the axis along y";
  EXPECT_FALSE(lying.IsOccupied(lying.CellOf({0.3, 0.0})));
}

TEST(OccupancyGrid, InflationGrowsABoxToARoundedRectangle) {
  const double a = 0.6, b = 0.4, r = 0.17;
  for (double yaw_deg : {0.0, 35.0}) {
    SCOPED_TRACE(yaw_deg);
    const OccupancyGrid grid =
        MakeOccupancyGrid(OpenFloor({Box({0.1, 0.2}, a, b, yaw_deg)}), kResolution_m, r);
    const double area_m2 = (a + 2 * r) * (b + 2 * r) - (4.0 - std::numbers::pi) * r * r;
    const double perimeter_m = 2 * (a + b) + 2 * std::numbers::pi * r;
    EXPECT_NEAR(OccupiedArea_m2(grid), area_m2, AreaTolerance_m2(perimeter_m, kResolution_m));
  }
}

TEST(OccupancyGrid, WallsOccupyTheirBandAndGrowInwards) {
  Scene scene = OpenFloor({});
  scene.room.size_x_m = 3.0;
  scene.room.size_y_m = 2.0;
  scene.room.walls = WallSpec{};
  scene.room.walls->thickness_m = 0.1;
  const double t = 0.1;
  const double band_m2 = 3.0 * 2.0 - (3.0 - 2 * t) * (2.0 - 2 * t);
  const OccupancyGrid grid = MakeOccupancyGrid(scene, kResolution_m);
  EXPECT_NEAR(OccupiedArea_m2(grid), band_m2, AreaTolerance_m2(2 * (3.0 + 2.0) * 2, kResolution_m));
  const double r = 0.2;
  const OccupancyGrid grown = MakeOccupancyGrid(scene, kResolution_m, r);
  const double grown_m2 = 3.0 * 2.0 - (3.0 - 2 * (t + r)) * (2.0 - 2 * (t + r));
  EXPECT_NEAR(OccupiedArea_m2(grown), grown_m2,
              AreaTolerance_m2(2 * (3.0 + 2.0) * 2, kResolution_m));
  EXPECT_FALSE(grown.IsOccupied(grown.CellOf({0.0, 0.0})));
}

TEST(OccupancyGrid, RejectsBadArguments) {
  const Scene scene = OpenFloor({});
  EXPECT_THROW(MakeOccupancyGrid(scene, 0.0), std::invalid_argument);
  EXPECT_THROW(MakeOccupancyGrid(scene, -0.1), std::invalid_argument);
  EXPECT_THROW(MakeOccupancyGrid(scene, std::nan("")), std::invalid_argument);
  EXPECT_THROW(MakeOccupancyGrid(scene, kResolution_m, -0.1), std::invalid_argument);
}

TEST(OccupancyGrid, PartialCellsAddAColumn) {
  Scene scene = OpenFloor({});
  scene.room.size_x_m = 1.005;
  scene.room.size_y_m = 1.0;
  const OccupancyGrid grid = MakeOccupancyGrid(scene, kResolution_m);
  EXPECT_EQ(grid.cols(), 101);
  EXPECT_EQ(grid.rows(), 100);
}

TEST(SceneGeometry, SignedDistanceOfARotatedBox) {
  const ObstacleSpec box = Box({1.0, 2.0}, 0.4, 0.2, 90.0);  // long side along y
  EXPECT_NEAR(FootprintSignedDistance_m(box, {1.0, 2.0}), -0.1, kTightTol);
  EXPECT_NEAR(FootprintSignedDistance_m(box, {1.3, 2.0}), 0.2, kTightTol);
  EXPECT_NEAR(FootprintSignedDistance_m(box, {1.0, 2.5}), 0.3, kTightTol);
  EXPECT_NEAR(FootprintSignedDistance_m(box, {1.4, 2.6}), std::hypot(0.3, 0.4), kTightTol);
  const AlignedBox2 bounds = FootprintBounds_W(box);
  EXPECT_TRUE(bounds.min_W.isApprox(Eigen::Vector2d(0.9, 1.8), kTightTol));
  EXPECT_TRUE(bounds.max_W.isApprox(Eigen::Vector2d(1.1, 2.2), kTightTol));
}

}  // namespace
}  // namespace fbn::sim
