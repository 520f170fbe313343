#include "sim/reachability.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "sim/occupancy_grid.h"
#include "tests/sim/test_scenes.h"

namespace fbn::sim {
namespace {

/// The B12's radius, the loader's default.
constexpr double kRobotRadius_m = 0.17;
/// A* lengths are octile lengths of cell-centre paths: within a couple of cells of the truth
/// for a straight run.
constexpr double kLengthTol_m = 2.0 * kReachabilityResolution_m;
constexpr double kPartitionThickness_m = 0.1;

/// The paper's 7 × 5 m walled room, start (−2.5, 0), goal (2.5, 0).
Scene Room() {
  Scene scene;
  scene.name = "room";
  scene.room.size_x_m = 7.0;
  scene.room.size_y_m = 5.0;
  scene.room.walls = WallSpec{};
  scene.robot.start = {-2.5, 0.0, 0.0};
  scene.goal_W = {2.5, 0.0};
  return scene;
}

/// Room() with a partition across it at x = 0 reaching both walls; a door of door_m (0: none)
/// whose lower edge is at door_y0_m.
Scene Partitioned(double door_m, double door_y0_m = 1.0) {
  Scene scene = Room();
  const double y_lo = -2.45, y_hi = 2.45;  // the free floor inside the 0.05 m walls
  const auto add = [&](double y0, double y1) {
    scene.obstacles.push_back(test::Box(static_cast<int>(scene.obstacles.size()) + 1,
                                        {0.0, (y0 + y1) / 2.0}, 0.0,
                                        {kPartitionThickness_m, y1 - y0, 0.5}));
  };
  if (door_m <= 0.0) {
    add(y_lo, y_hi);
  } else {
    add(y_lo, door_y0_m);
    add(door_y0_m + door_m, y_hi);
  }
  return scene;
}

TEST(Reachability, EmptyRoomIsReachableAlongTheStraightLine) {
  const GroundTruthPath path = FindGroundTruthPath(Room());
  ASSERT_TRUE(path.reachable());
  EXPECT_EQ(path.status, ReachabilityStatus::kReachable);
  EXPECT_NEAR(path.length_m, 5.0, kLengthTol_m);
  EXPECT_EQ(path.turns(), 0);
  ASSERT_EQ(path.waypoints_W.size(), 2u);
  EXPECT_DOUBLE_EQ(path.inflate_m, kRobotRadius_m) << "the scene's robot radius by default";
  EXPECT_DOUBLE_EQ(path.resolution_m, kReachabilityResolution_m);
}

TEST(Reachability, AWallAcrossTheRoomMakesTheGoalUnreachable) {
  const GroundTruthPath path = FindGroundTruthPath(Partitioned(0.0));
  EXPECT_EQ(path.status, ReachabilityStatus::kNoPath);
  EXPECT_FALSE(path.reachable());
  EXPECT_LT(path.length_m, 0.0);
  EXPECT_TRUE(path.waypoints_W.empty());
  EXPECT_EQ(path.turns(), 0);
}

TEST(Reachability, ADoorOf0Point6MetresLetsTheRobotThrough) {
  const Scene scene = Partitioned(0.6);
  const GroundTruthPath path = FindGroundTruthPath(scene);
  ASSERT_TRUE(path.reachable());
  // Through the door: up to y ≈ 1.3 and back down, longer than the straight line.
  EXPECT_GT(path.length_m, 5.0 + kLengthTol_m);
  EXPECT_GE(path.turns(), 1);
  const bool through_door =
      std::any_of(path.waypoints_W.begin(), path.waypoints_W.end(),
                  [](const Eigen::Vector2d& p) { return p.y() > 1.0 && p.y() < 1.6; });
  EXPECT_TRUE(through_door);
  // Every waypoint is free in the configuration space.
  const OccupancyGrid grid = MakeOccupancyGrid(scene, kReachabilityResolution_m, kRobotRadius_m);
  for (const Eigen::Vector2d& p : path.waypoints_W) EXPECT_FALSE(grid.IsOccupied(grid.CellOf(p)));
}

TEST(Reachability, ADoorOf0Point3MetresIsTooNarrowForTheB12) {
  EXPECT_EQ(FindGroundTruthPath(Partitioned(0.3)).status, ReachabilityStatus::kNoPath);
  // ... but not for a robot of radius 0.1 m.
  Scene small = Partitioned(0.3);
  small.robot.radius_m = 0.1;
  EXPECT_TRUE(GoalReachable(small));
}

TEST(Reachability, InflationCanBeGivenApartFromTheRobotsRadius) {
  const Scene scene = Partitioned(0.6);
  ReachabilityOptions options;
  options.inflate_m = 0.25;  // the 0.6 m door leaves 0.1 m for the centre
  EXPECT_TRUE(GoalReachable(scene, options));
  options.inflate_m = 0.31;  // leaves none
  const GroundTruthPath path = FindGroundTruthPath(scene, options);
  EXPECT_FALSE(path.reachable());
  EXPECT_DOUBLE_EQ(path.inflate_m, 0.31);
}

TEST(Reachability, BlockedStartAndGoalAreTheirOwnStatus) {
  Scene scene = Room();
  scene.obstacles.push_back(test::Box(1, {2.5, 0.1}, 0.0, {0.3, 0.3, 0.3}));
  EXPECT_EQ(FindGroundTruthPath(scene).status, ReachabilityStatus::kGoalBlocked);
  scene.obstacles.push_back(test::Box(2, {-2.5, 0.0}, 0.0, {0.3, 0.3, 0.3}));
  EXPECT_EQ(FindGroundTruthPath(scene).status, ReachabilityStatus::kStartBlocked);
  scene = Room();
  scene.goal_W = {9.0, 0.0};  // outside the room
  EXPECT_EQ(FindGroundTruthPath(scene).status, ReachabilityStatus::kGoalBlocked);
  EXPECT_EQ(ReachabilityStatusName(ReachabilityStatus::kNoPath), "no path");
}

TEST(Reachability, TheSimplifiedPathStaysWithinItsToleranceOfTheGridPath) {
  // Round a single box: one or two turns, not the grid's staircase.
  Scene scene = Room();
  scene.obstacles.push_back(test::Box(1, {0.0, 0.0}, 0.0, {0.5, 1.0, 0.5}));
  const GroundTruthPath path = FindGroundTruthPath(scene);
  ASSERT_TRUE(path.reachable());
  EXPECT_GE(path.turns(), 1);
  EXPECT_LE(path.turns(), 4);
  // It begins and ends in the cells of the start and the goal.
  const double half_cell_m = kReachabilityResolution_m / 2.0 + 1e-12;
  EXPECT_LE((path.waypoints_W.front() - Eigen::Vector2d(-2.5, 0.0)).lpNorm<Eigen::Infinity>(),
            half_cell_m);
  EXPECT_LE((path.waypoints_W.back() - scene.goal_W).lpNorm<Eigen::Infinity>(), half_cell_m);
}

TEST(Reachability, BadOptionsThrow) {
  ReachabilityOptions options;
  options.resolution_m = 0.0;
  EXPECT_THROW(FindGroundTruthPath(Room(), options), std::invalid_argument);
  options = {};
  options.simplify_tolerance_m = -1.0;
  EXPECT_THROW(FindGroundTruthPath(Room(), options), std::invalid_argument);
}

TEST(Reachability, EveryLibrarySceneAgreesWithItsExpectation) {
  int count = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::filesystem::path(FBN_SOURCE_DIR) / "scenes")) {
    if (entry.path().extension() != ".yaml") continue;
    const Scene scene = LoadScene(entry.path());
    EXPECT_EQ(GoalReachable(scene), scene.expect.goal_reachable) << entry.path();
    ++count;
  }
  EXPECT_GE(count, 14);
}

}  // namespace
}  // namespace fbn::sim
