#include "sim/scene_generator.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "sim/reachability.h"
#include "sim/scene_geometry.h"

namespace fbn::sim {
namespace {

/// Scenes of each kind the rules are checked on.
constexpr int kScenesPerKind = 5;
constexpr std::uint64_t kSeed = 1;
/// The rules' bounds, written out where the header's constants would only repeat themselves.
constexpr double kMaxOdometrySigmaGenerated = 0.02;
constexpr double kTightTol = 1e-9;

Eigen::Vector2d StartOf(const Scene& s) { return {s.robot.start.x_m, s.robot.start.y_m}; }

TEST(SceneGenerator, KindNamesRoundTrip) {
  for (const SceneKind kind : kAllSceneKinds) {
    EXPECT_EQ(SceneKindFromName(SceneKindName(kind)), kind);
    EXPECT_NE(SceneKindNames().find(SceneKindName(kind)), std::string::npos);
  }
  EXPECT_FALSE(SceneKindFromName("all").has_value());
  EXPECT_FALSE(SceneKindFromName("Maze").has_value());
  EXPECT_FALSE(SceneKindFromName("").has_value());
  EXPECT_EQ(GeneratedSceneName(SceneKind::kMaze, 12, 7), "maze_12_0007");
}

TEST(SceneGenerator, TheSameArgumentsGiveTheSameBytes) {
  for (const SceneKind kind : kAllSceneKinds) {
    SCOPED_TRACE(std::string(SceneKindName(kind)));
    const GeneratedScene a = GenerateScene(kind, kSeed, 3);
    const GeneratedScene b = GenerateScene(kind, kSeed, 3);
    EXPECT_EQ(a.yaml, b.yaml);
    EXPECT_NE(GenerateScene(kind, kSeed + 1, 3).yaml, a.yaml) << "another seed, another scene";
    EXPECT_NE(GenerateScene(kind, kSeed, 4).yaml, a.yaml) << "another index, another scene";
  }
}

TEST(SceneGenerator, BadIndexThrows) {
  EXPECT_THROW(GenerateScene(SceneKind::kClutter, kSeed, -1), std::invalid_argument);
  EXPECT_THROW(GenerateScene(SceneKind::kClutter, kSeed, kMaxSceneIndex + 1),
               std::invalid_argument);
}

TEST(SceneGenerator, MaxCyclesFollowTheRule) {
  EXPECT_EQ(MaxCyclesForPath(5.0, 0), kMinGeneratedCycles) << "10 + 0 + 10";
  EXPECT_EQ(MaxCyclesForPath(5.01, 2), 11 + 4 + 10);
  EXPECT_EQ(MaxCyclesForPath(14.0, 8), 28 + 16 + 10);
  EXPECT_EQ(MaxCyclesForPath(500.0, 0), kMaxCycles);
  EXPECT_EQ(MaxCyclesForSearch(15.0), 30 + 10);
}

class SceneGeneratorKindTest : public ::testing::TestWithParam<SceneKind> {};

// Every kind's scenes load, keep the rules, and say what the ground truth says.
TEST_P(SceneGeneratorKindTest, ScenesLoadKeepTheRulesAndAgreeWithAStar) {
  const SceneKind kind = GetParam();
  const bool reachable = SceneKindGoalReachable(kind);
  for (int index = 0; index < kScenesPerKind; ++index) {
    const GeneratedScene g = GenerateScene(kind, kSeed, index);
    SCOPED_TRACE(g.name + "\n" + g.yaml);
    Scene scene;
    ASSERT_NO_THROW(scene = ParseScene(g.yaml, g.name + ".yaml"));
    EXPECT_EQ(scene.name, g.name);
    EXPECT_EQ(g.kind, kind);
    EXPECT_GE(g.attempts, 1);
    EXPECT_LE(g.attempts, kMaxGenerationAttempts);
    EXPECT_FALSE(scene.description.empty());

    // Expectations agree with A* at the robot's radius, and max_cycles follows the rule.
    EXPECT_EQ(scene.expect.goal_reachable, reachable);
    const GroundTruthPath truth = FindGroundTruthPath(scene);
    EXPECT_EQ(truth.reachable(), scene.expect.goal_reachable);
    EXPECT_EQ(g.truth.reachable(), truth.reachable());
    EXPECT_EQ(scene.expect.max_collisions, 0);
    EXPECT_LE(scene.expect.max_cycles, kMaxCycles);
    EXPECT_GE(scene.expect.max_cycles, kMinGeneratedCycles);
    if (reachable) {
      EXPECT_EQ(scene.expect.max_cycles, MaxCyclesForPath(truth.length_m, truth.turns()));
      // Every passage on some way is at least kMinGeneratedGap_m wide.
      ReachabilityOptions wide;
      wide.inflate_m = kMinGeneratedGap_m / 2.0;
      EXPECT_TRUE(GoalReachable(scene, wide));
    } else {
      EXPECT_EQ(truth.status, ReachabilityStatus::kNoPath);
      ReachabilityOptions thin;
      thin.inflate_m = kSealedInflate_m;
      EXPECT_FALSE(GoalReachable(scene, thin)) << "sealed with a margin";
    }

    // Geometry: distance, clearance; the noise in range.
    const Eigen::Vector2d start = StartOf(scene);
    const double distance_m = (scene.goal_W - start).norm();
    EXPECT_GE(distance_m, kMinGoalDistance_m);
    EXPECT_LE(distance_m, kMaxGoalDistance_m);
    const double clearance_m = scene.robot.radius_m + kGeneratedClearance_m - kTightTol;
    EXPECT_GE(Clearance_m(scene, start), clearance_m);
    EXPECT_GE(Clearance_m(scene, scene.goal_W), clearance_m);
    EXPECT_TRUE(scene.room.walls.has_value());
    EXPECT_GE(scene.noise.odometry.translation_sigma_m, 0.0);
    EXPECT_LE(scene.noise.odometry.translation_sigma_m, kMaxOdometrySigmaGenerated);
    EXPECT_GE(scene.noise.odometry.rotation_sigma_rad, 0.0);
    EXPECT_LE(scene.noise.odometry.rotation_sigma_rad, kMaxOdometrySigmaGenerated);
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, SceneGeneratorKindTest, ::testing::ValuesIn(kAllSceneKinds),
                         [](const ::testing::TestParamInfo<SceneKind>& kind) {
                           return std::string(SceneKindName(kind.param));
                         });

TEST(SceneGenerator, KindsHaveTheirFeatures) {
  for (int index = 0; index < kScenesPerKind; ++index) {
    // Dim rooms: one ambient light and one lamp, a dark floor.
    const Scene dim = GenerateScene(SceneKind::kDim, kSeed, index).scene;
    ASSERT_EQ(dim.lights.size(), 2u);
    EXPECT_EQ(dim.lights[0].type, LightType::kAmbient);
    EXPECT_EQ(dim.lights[1].type, LightType::kPoint);
    EXPECT_LE(dim.lights[0].intensity, 0.1);
    EXPECT_LE(dim.room.floor.mean_intensity, 0.45);
    // A maze has many walls; a corridor's and an office's layout a few boxes at least.
    EXPECT_GE(GenerateScene(SceneKind::kMaze, kSeed, index).scene.obstacles.size(), 4u);
    EXPECT_GE(GenerateScene(SceneKind::kCorridor, kSeed, index).scene.obstacles.size(), 4u);
    EXPECT_GE(GenerateScene(SceneKind::kOffice, kSeed, index).scene.obstacles.size(), 2u);
    // A detour's or an office's straight line is blocked: the shortest path is longer.
    for (const SceneKind kind : {SceneKind::kDetour, SceneKind::kOffice}) {
      const GeneratedScene g = GenerateScene(kind, kSeed, index);
      const double straight_m = (g.scene.goal_W - StartOf(g.scene)).norm();
      EXPECT_GT(g.truth.length_m, straight_m + 0.1) << g.name;
      EXPECT_GE(g.truth.turns(), 1) << g.name;
    }
  }
}

TEST(SceneGenerator, ScenesVaryInRoomFloorLightHeadingAndNoise) {
  std::set<double> widths, headings, sigmas;
  std::set<FloorTexture> textures;
  std::set<LightType> lamps;
  for (const SceneKind kind : kAllSceneKinds) {
    for (int index = 0; index < kScenesPerKind; ++index) {
      const Scene s = GenerateScene(kind, kSeed, index).scene;
      widths.insert(s.room.size_x_m);
      headings.insert(s.robot.start.yaw_rad);
      sigmas.insert(s.noise.odometry.translation_sigma_m);
      textures.insert(s.room.floor.texture);
      lamps.insert(s.lights.back().type);
    }
  }
  const std::size_t scenes = std::size(kAllSceneKinds) * kScenesPerKind;
  EXPECT_GE(widths.size(), scenes / 2);
  EXPECT_GE(headings.size(), scenes / 2);
  EXPECT_GE(sigmas.size(), 10u);
  EXPECT_EQ(textures.size(), 2u) << "carpet and tile";
  EXPECT_EQ(lamps.size(), 2u) << "directional and point lights";
}

}  // namespace
}  // namespace fbn::sim
