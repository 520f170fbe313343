/// Every scene of scenes/ loads and is physically sensible: the robot starts inside the room, clear
/// of every obstacle by a margin; the goal lies on free floor the robot's centre can occupy; and
/// the goal is reachable on the configuration-space occupancy grid exactly when the scene says so.
/// Then the named scenes have the features they are named for.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "sim/occupancy_grid.h"
#include "sim/scene.h"
#include "sim/scene_geometry.h"

namespace fbn::sim {
namespace {

constexpr std::size_t kMinScenes = 12;
/// The gap kept between the robot's disc at its start and every obstacle footprint.
constexpr double kStartClearance_m = 0.25;
/// Grid resolution for the reachability check: ≤ 1/5 of the narrowest free passage in the
/// library (corridor: 0.442 − 0.34 = 0.10 m of room for the robot's centre).
constexpr double kReachabilityResolution_m = 0.01;
constexpr double kTightTol = 1e-9;
/// The paper's room: "about 35 m²".
constexpr double kPaperRoomArea_m2 = 35.0;
constexpr double kPaperRoomAreaTol_m2 = 3.0;

const std::filesystem::path kScenesDir = std::filesystem::path(FBN_SOURCE_DIR) / "scenes";

std::vector<std::filesystem::path> SceneFiles() {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(kScenesDir)) {
    if (entry.path().extension() == ".yaml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

Scene Load(const std::string& stem) { return LoadScene(kScenesDir / (stem + ".yaml")); }

Eigen::Vector2d StartOf(const Scene& s) { return {s.robot.start.x_m, s.robot.start.y_m}; }

/// Whether the robot's centre can travel from start to goal through free cells of the grid
/// grown by the robot's radius (4-connected flood fill).
bool GoalReachable(const Scene& scene) {
  OccupancyGrid grid = MakeOccupancyGrid(scene, kReachabilityResolution_m, scene.robot.radius_m);
  const Eigen::Vector2i start = grid.CellOf(StartOf(scene));
  const Eigen::Vector2i goal = grid.CellOf(scene.goal_W);
  if (!grid.Contains(start) || !grid.Contains(goal)) return false;
  if (grid.IsOccupied(start) || grid.IsOccupied(goal)) return false;
  constexpr int kReached = 128;
  constexpr int kFourConnected = 4;
  cv::floodFill(grid.occupied, cv::Point(start.x(), start.y()), cv::Scalar(kReached), nullptr,
                cv::Scalar(), cv::Scalar(), kFourConnected);
  return grid.occupied.at<unsigned char>(goal.y(), goal.x()) == kReached;
}

TEST(SceneLibrary, HasEnoughScenesWithUniqueNamesMatchingTheirFiles) {
  const auto files = SceneFiles();
  EXPECT_GE(files.size(), kMinScenes);
  std::set<std::string> names;
  for (const auto& f : files) {
    const Scene s = LoadScene(f);
    EXPECT_EQ(s.name, f.stem().string());
    EXPECT_FALSE(s.description.empty()) << f;
    names.insert(s.name);
  }
  EXPECT_EQ(names.size(), files.size());
}

class SceneLibraryTest : public ::testing::TestWithParam<std::filesystem::path> {};

TEST_P(SceneLibraryTest, IsValidAndPhysicallySensible) {
  Scene scene;
  ASSERT_NO_THROW(scene = LoadScene(GetParam()));
  const AlignedBox2 interior = RoomInterior_W(scene.room);
  const double r = scene.robot.radius_m;
  const Eigen::Vector2d start = StartOf(scene);
  EXPECT_TRUE(interior.Contains(AlignedBox2{start.array() - r, start.array() + r}))
      << "the robot's disc at the start lies inside the room";
  EXPECT_TRUE(interior.Contains(scene.goal_W)) << "the goal lies inside the room";
  for (const ObstacleSpec& o : scene.obstacles) {
    SCOPED_TRACE("obstacle " + std::to_string(o.id) + " '" + o.name + "'");
    EXPECT_GE(FootprintSignedDistance_m(o, start) - r, kStartClearance_m);
    EXPECT_GE(FootprintSignedDistance_m(o, scene.goal_W), r) << "the robot can stand on the goal";
  }
  EXPECT_EQ(GoalReachable(scene), scene.expect.goal_reachable);
}

INSTANTIATE_TEST_SUITE_P(Scenes, SceneLibraryTest, ::testing::ValuesIn(SceneFiles()),
                         [](const ::testing::TestParamInfo<std::filesystem::path>& file) {
                           return file.param.stem().string();
                         });

TEST(SceneLibrary, PaperRoomIsAWalledCarpetRoomOfAbout35SquareMetresWithBoxes) {
  const Scene s = Load("paper_room");
  EXPECT_NEAR(s.room.size_x_m * s.room.size_y_m, kPaperRoomArea_m2, kPaperRoomAreaTol_m2);
  EXPECT_TRUE(s.room.walls.has_value());
  EXPECT_EQ(s.room.floor.texture, FloorTexture::kCarpet);
  ASSERT_GE(s.obstacles.size(), 3u);
  for (const ObstacleSpec& o : s.obstacles) {
    EXPECT_EQ(o.shape, ShapeType::kBox);
    EXPECT_GT(o.position_W.x(), s.robot.start.x_m) << "between start and goal";
    EXPECT_LT(o.position_W.x(), s.goal_W.x()) << "between start and goal";
  }
}

TEST(SceneLibrary, MarkerLiesAcrossTheLineToTheGoal1Point5MetresAhead) {
  const Scene s = Load("marker");
  ASSERT_EQ(s.obstacles.size(), 1u);
  const ObstacleSpec& m = s.obstacles[0];
  EXPECT_EQ(m.shape, ShapeType::kCylinder);
  EXPECT_TRUE(m.lying);
  EXPECT_NEAR(m.radius_m, 0.01, kTightTol);
  EXPECT_NEAR(2.0 * m.radius_m, 0.02, kTightTol) << "2 cm tall";
  EXPECT_NEAR((m.position_W - StartOf(s)).norm(), 1.5, kTightTol);
  const Eigen::Vector2d to_goal = (s.goal_W - StartOf(s)).normalized();
  const Eigen::Vector2d to_marker = m.position_W - StartOf(s);
  EXPECT_NEAR(to_goal.x() * to_marker.y() - to_goal.y() * to_marker.x(), 0.0, kTightTol)
      << "on the straight line";
  EXPECT_LT(FootprintSignedDistance_m(m, m.position_W), 0.0);
}

TEST(SceneLibrary, UTrapOpensTowardsTheRobotAroundTheStraightLine) {
  const Scene s = Load("u_trap");
  ASSERT_EQ(s.obstacles.size(), 3u);
  // Walking the straight line from start to goal, the robot enters the U and meets its back.
  const Eigen::Vector2d start = StartOf(s);
  const OccupancyGrid grid = MakeOccupancyGrid(s, kReachabilityResolution_m);
  bool hit = false;
  constexpr int kSteps = 1000;
  constexpr double kArmReach_m = 0.5;  ///< how far back towards the robot the arms reach, at least
  for (int i = 0; i <= kSteps && !hit; ++i) {
    const Eigen::Vector2d p = start + (s.goal_W - start) * (static_cast<double>(i) / kSteps);
    hit = grid.IsOccupied(grid.CellOf(p));
    // Beside the hit point both arms of the U are there, above and below the line.
    if (hit) {
      int arms = 0;
      for (const ObstacleSpec& o : s.obstacles) {
        const AlignedBox2 b = FootprintBounds_W(o);
        if (b.min_W.x() < p.x() - kArmReach_m && (b.min_W.y() > p.y() || b.max_W.y() < p.y()))
          ++arms;
      }
      EXPECT_EQ(arms, 2) << "two arms reach back towards the robot";
    }
  }
  EXPECT_TRUE(hit);
}

TEST(SceneLibrary, CorridorIs1Point3RobotDiametersWide) {
  const Scene s = Load("corridor");
  std::vector<double> inner_faces_y;
  for (const ObstacleSpec& o : s.obstacles) {
    if (o.name.rfind("corridor_", 0) != 0) continue;
    const AlignedBox2 b = FootprintBounds_W(o);
    inner_faces_y.push_back(o.position_W.y() > 0 ? b.min_W.y() : b.max_W.y());
  }
  ASSERT_EQ(inner_faces_y.size(), 2u);
  const double width_m = std::abs(inner_faces_y[0] - inner_faces_y[1]);
  EXPECT_NEAR(width_m, 1.3 * 2.0 * s.robot.radius_m, kTightTol);
}

TEST(SceneLibrary, ClutterIsDenseAndMixed) {
  const Scene s = Load("clutter");
  EXPECT_GE(s.obstacles.size(), 15u);
  std::set<ShapeType> shapes;
  for (const ObstacleSpec& o : s.obstacles) shapes.insert(o.shape);
  EXPECT_EQ(shapes.size(), 3u);
  EXPECT_TRUE(s.expect.goal_reachable);
}

TEST(SceneLibrary, UnreachableGoalIsEnclosed) {
  const Scene s = Load("unreachable");
  EXPECT_FALSE(s.expect.goal_reachable);
  EXPECT_FALSE(GoalReachable(s));
  Scene without_ring = s;
  without_ring.obstacles.clear();
  EXPECT_TRUE(GoalReachable(without_ring)) << "the ring, not the room, blocks the goal";
}

TEST(SceneLibrary, VariantsHaveTheirFeature) {
  EXPECT_TRUE(Load("empty_room").obstacles.empty());
  EXPECT_EQ(Load("single_box").obstacles.size(), 1u);
  EXPECT_EQ(Load("tile_floor").room.floor.texture, FloorTexture::kTile);
  EXPECT_FALSE(Load("open_floor").room.walls.has_value());
  const Scene vga = Load("vga");
  EXPECT_EQ(vga.camera.width_px, 640);
  EXPECT_EQ(vga.camera.height_px, 480);
  for (const ObstacleSpec& o : Load("spheres").obstacles) EXPECT_EQ(o.shape, ShapeType::kSphere);
  bool upright = false, lying = false;
  for (const ObstacleSpec& o : Load("cylinders").obstacles) {
    EXPECT_EQ(o.shape, ShapeType::kCylinder);
    (o.lying ? lying : upright) = true;
  }
  EXPECT_TRUE(upright && lying);
}

}  // namespace
}  // namespace fbn::sim
