#include "sim/scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace fbn::sim {
namespace {

constexpr double kTightTol = 1e-12;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
/// The corpus must cover at least this many malformed files (the brief's list).
constexpr std::size_t kMinBadScenes = 15;

const std::filesystem::path kBadScenesDir =
    std::filesystem::path(FBN_SOURCE_DIR) / "tests" / "data" / "bad_scenes";

/// Runs ParseScene and returns the SceneError's problems; fails the test when nothing throws.
std::vector<std::string> ProblemsOf(const std::string& yaml_text,
                                    const std::string& source = "t.yaml") {
  try {
    ParseScene(yaml_text, source);
  } catch (const SceneError& e) {
    return e.problems();
  }
  ADD_FAILURE() << "no SceneError for:\n" << yaml_text;
  return {};
}

bool AnyContains(const std::vector<std::string>& lines, const std::string& a,
                 const std::string& b = "") {
  return std::any_of(lines.begin(), lines.end(), [&](const std::string& l) {
    return l.find(a) != std::string::npos && l.find(b) != std::string::npos;
  });
}

std::string JoinLines(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

/// A valid scene with only the required keys.
const char* const kMinimalScene = R"(name: minimal
room:
  size_m: [4.0, 3.0]
robot:
  start: {x_m: -1.0, y_m: 0.5}
goal: {x_m: 1.0, y_m: -0.5}
)";

/// A valid scene giving every key, each with a value different from its default.
const char* const kFullScene = R"(name: full
description: "Every key given"
room:
  size_m: [6.0, 4.0]
  floor: {texture: tile, seed: 17, tile_size_m: 0.25, mean_intensity: 0.5, contrast: 0.3}
  walls: {height_m: 1.2, thickness_m: 0.1, intensity: 0.6}
lights:
  - {type: ambient, intensity: 0.2}
  - {type: directional, direction: [0.0, 3.0, -4.0], intensity: 0.5}
  - {type: point, position_m: [0.5, -0.5, 2.0], intensity: 0.3}
obstacles:
  - {shape: box, name: crate, position_m: [1.5, 0.2], yaw_deg: 15, size_m: [0.4, 0.3, 0.35],
     intensity: 0.7, pattern: checker, pattern_scale_m: 0.05, pattern_seed: 3, mass_kg: 2.5}
  - {shape: cylinder, name: pipe, position_m: [0.0, 1.0], yaw_deg: -90, radius_m: 0.05,
     length_m: 0.4, lying: true, pattern: uniform}
  - shape: sphere
    position_m: [0.5, -1.0]
    radius_m: 0.15
robot:
  start: {x_m: -2.0, y_m: 0.5, yaw_deg: 45}
  radius_m: 0.2
  height_m: 0.5
  mass_kg: 20
  limits: {max_translate_velocity_mps: 0.3, translate_acceleration_mps2: 0.4,
           max_rotate_velocity_radps: 1.2, rotate_acceleration_radps2: 2.5}
camera:
  model: WAT-902A
  resolution: [640, 480]
  height_m: 0.55
  tilt_deg: 25
  forward_m: 0.05
goal: {x_m: 2.2, y_m: -0.8}
noise:
  seed: 99
  image_sigma: 1.5
  odometry: {translation_sigma_m: 0.02, rotation_sigma_rad: 0.03}
expect:
  goal_reachable: false
  goal_radius_m: 0.3
  max_collisions: 2
  max_cycles: 12
)";

TEST(SceneParse, FullSceneRoundTripsToTheStruct) {
  const Scene s = ParseScene(kFullScene, "full.yaml");
  EXPECT_EQ(s.name, "full");
  EXPECT_EQ(s.description, "Every key given");
  EXPECT_TRUE(s.source.empty());

  EXPECT_DOUBLE_EQ(s.room.size_x_m, 6.0);
  EXPECT_DOUBLE_EQ(s.room.size_y_m, 4.0);
  EXPECT_EQ(s.room.floor.texture, FloorTexture::kTile);
  EXPECT_EQ(s.room.floor.seed, 17u);
  EXPECT_DOUBLE_EQ(s.room.floor.tile_size_m, 0.25);
  EXPECT_DOUBLE_EQ(s.room.floor.mean_intensity, 0.5);
  EXPECT_DOUBLE_EQ(s.room.floor.contrast, 0.3);
  ASSERT_TRUE(s.room.walls.has_value());
  EXPECT_DOUBLE_EQ(s.room.walls->height_m, 1.2);
  EXPECT_DOUBLE_EQ(s.room.walls->thickness_m, 0.1);
  EXPECT_DOUBLE_EQ(s.room.walls->intensity, 0.6);

  ASSERT_EQ(s.lights.size(), 3u);
  EXPECT_EQ(s.lights[0].type, LightType::kAmbient);
  EXPECT_DOUBLE_EQ(s.lights[0].intensity, 0.2);
  EXPECT_EQ(s.lights[1].type, LightType::kDirectional);
  EXPECT_TRUE(s.lights[1].direction_W.isApprox(Eigen::Vector3d(0.0, 0.6, -0.8), kTightTol))
      << "directions are normalised";
  EXPECT_EQ(s.lights[2].type, LightType::kPoint);
  EXPECT_TRUE(s.lights[2].position_W.isApprox(Eigen::Vector3d(0.5, -0.5, 2.0), kTightTol));

  ASSERT_EQ(s.obstacles.size(), 3u);
  const ObstacleSpec& crate = s.obstacles[0];
  EXPECT_EQ(crate.id, 1);
  EXPECT_EQ(crate.line, 12);
  EXPECT_EQ(crate.name, "crate");
  EXPECT_EQ(crate.shape, ShapeType::kBox);
  EXPECT_TRUE(crate.position_W.isApprox(Eigen::Vector2d(1.5, 0.2), kTightTol));
  EXPECT_NEAR(crate.yaw_rad, 15.0 * kRadPerDeg, kTightTol);
  EXPECT_TRUE(crate.size_m.isApprox(Eigen::Vector3d(0.4, 0.3, 0.35), kTightTol));
  EXPECT_DOUBLE_EQ(crate.intensity, 0.7);
  EXPECT_EQ(crate.pattern, SurfacePattern::kChecker);
  EXPECT_DOUBLE_EQ(crate.pattern_scale_m, 0.05);
  EXPECT_EQ(crate.pattern_seed, 3u);
  EXPECT_DOUBLE_EQ(crate.mass_kg, 2.5);
  const ObstacleSpec& pipe = s.obstacles[1];
  EXPECT_EQ(pipe.id, 2);
  EXPECT_EQ(pipe.line, 14);
  EXPECT_EQ(pipe.shape, ShapeType::kCylinder);
  EXPECT_NEAR(pipe.yaw_rad, -std::numbers::pi / 2.0, kTightTol);
  EXPECT_DOUBLE_EQ(pipe.radius_m, 0.05);
  EXPECT_DOUBLE_EQ(pipe.length_m, 0.4);
  EXPECT_TRUE(pipe.lying);
  EXPECT_EQ(pipe.pattern, SurfacePattern::kUniform);
  const ObstacleSpec& ball = s.obstacles[2];
  EXPECT_EQ(ball.id, 3);
  EXPECT_EQ(ball.line, 16);
  EXPECT_EQ(ball.shape, ShapeType::kSphere);
  EXPECT_DOUBLE_EQ(ball.radius_m, 0.15);
  EXPECT_TRUE(ball.name.empty());

  EXPECT_DOUBLE_EQ(s.robot.start.x_m, -2.0);
  EXPECT_DOUBLE_EQ(s.robot.start.y_m, 0.5);
  EXPECT_NEAR(s.robot.start.yaw_rad, std::numbers::pi / 4.0, kTightTol);
  EXPECT_DOUBLE_EQ(s.robot.radius_m, 0.2);
  EXPECT_DOUBLE_EQ(s.robot.height_m, 0.5);
  EXPECT_DOUBLE_EQ(s.robot.mass_kg, 20.0);
  EXPECT_DOUBLE_EQ(s.robot.limits.max_translate_velocity_mps, 0.3);
  EXPECT_DOUBLE_EQ(s.robot.limits.translate_acceleration_mps2, 0.4);
  EXPECT_DOUBLE_EQ(s.robot.limits.max_rotate_velocity_radps, 1.2);
  EXPECT_DOUBLE_EQ(s.robot.limits.rotate_acceleration_radps2, 2.5);

  EXPECT_EQ(s.camera.model, "WAT-902A");
  EXPECT_EQ(s.camera.width_px, 640);
  EXPECT_EQ(s.camera.height_px, 480);
  EXPECT_DOUBLE_EQ(s.camera.height_m, 0.55);
  EXPECT_NEAR(s.camera.tilt_rad, 25.0 * kRadPerDeg, kTightTol);
  EXPECT_DOUBLE_EQ(s.camera.forward_m, 0.05);

  EXPECT_TRUE(s.goal_W.isApprox(Eigen::Vector2d(2.2, -0.8), kTightTol));
  EXPECT_EQ(s.noise.seed, 99u);
  EXPECT_DOUBLE_EQ(s.noise.image_sigma, 1.5);
  EXPECT_DOUBLE_EQ(s.noise.odometry.translation_sigma_m, 0.02);
  EXPECT_DOUBLE_EQ(s.noise.odometry.rotation_sigma_rad, 0.03);
  EXPECT_FALSE(s.expect.goal_reachable);
  EXPECT_DOUBLE_EQ(s.expect.goal_radius_m, 0.3);
  EXPECT_EQ(s.expect.max_collisions, 2);
  EXPECT_EQ(s.expect.max_cycles, 12);
}

TEST(SceneParse, DefaultsApplyWhenOptionalKeysAreAbsent) {
  const Scene s = ParseScene(kMinimalScene, "minimal.yaml");
  const FloorSpec floor;
  const RobotSpec robot;
  const CameraMountSpec camera;
  const NoiseSpec noise;
  const Expectations expect;
  EXPECT_EQ(s.name, "minimal");
  EXPECT_TRUE(s.description.empty());
  EXPECT_FALSE(s.room.walls.has_value()) << "no walls key: an open floor";
  EXPECT_EQ(s.room.floor.texture, floor.texture);
  EXPECT_EQ(s.room.floor.seed, floor.seed);
  EXPECT_EQ(s.room.floor.tile_size_m, floor.tile_size_m);
  EXPECT_EQ(s.room.floor.mean_intensity, floor.mean_intensity);
  EXPECT_EQ(s.room.floor.contrast, floor.contrast);
  EXPECT_TRUE(s.obstacles.empty());
  EXPECT_EQ(s.robot.start.yaw_rad, 0.0);
  EXPECT_EQ(s.robot.radius_m, robot.radius_m);
  EXPECT_EQ(s.robot.height_m, robot.height_m);
  EXPECT_EQ(s.robot.mass_kg, robot.mass_kg);
  EXPECT_EQ(s.robot.limits.max_translate_velocity_mps, robot.limits.max_translate_velocity_mps);
  EXPECT_EQ(s.camera.model, camera.model);
  EXPECT_EQ(s.camera.width_px, camera.width_px);
  EXPECT_EQ(s.camera.height_px, camera.height_px);
  EXPECT_EQ(s.camera.tilt_rad, camera.tilt_rad);
  EXPECT_EQ(s.noise.seed, noise.seed);
  EXPECT_EQ(s.noise.image_sigma, noise.image_sigma);
  EXPECT_EQ(s.noise.odometry.translation_sigma_m, noise.odometry.translation_sigma_m);
  EXPECT_EQ(s.expect.goal_reachable, expect.goal_reachable);
  EXPECT_EQ(s.expect.goal_radius_m, expect.goal_radius_m);
  EXPECT_EQ(s.expect.max_cycles, expect.max_cycles);

  // The default lighting: one ambient 0.35 and one directional 0.65 going down.
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_EQ(s.lights[0].type, LightType::kAmbient);
  EXPECT_DOUBLE_EQ(s.lights[0].intensity, 0.35);
  EXPECT_EQ(s.lights[1].type, LightType::kDirectional);
  EXPECT_DOUBLE_EQ(s.lights[1].intensity, 0.65);
  EXPECT_NEAR(s.lights[1].direction_W.norm(), 1.0, kTightTol);
  EXPECT_LT(s.lights[1].direction_W.z(), 0.0);
}

TEST(SceneParse, EmptyWallsMapGivesDefaultWalls) {
  const Scene s = ParseScene(R"(name: w
room: {size_m: [4, 3], walls: {}}
robot: {start: {x_m: 0, y_m: 0}}
goal: {x_m: 1, y_m: 0}
)",
                             "w.yaml");
  ASSERT_TRUE(s.room.walls.has_value());
  EXPECT_EQ(s.room.walls->thickness_m, WallSpec{}.thickness_m);
}

TEST(SceneErrors, MessageNamesFileLineColumnKeyExpectationAndFoundValue) {
  const auto problems = ProblemsOf(R"(name: x
room:
  size_m: [4.0, 3.0]
robot:
  start: {x_m: 0, y_m: 0}
goal: {x_m: 1, y_m: 0}
obstacles:
  - {shape: box, position_m: [1, 1], size_m: [0.2, -0.3, 0.1]}
)",
                                   "scenes/bad.yaml");
  ASSERT_EQ(problems.size(), 1u) << JoinLines(problems);
  EXPECT_EQ(problems[0],
            "scenes/bad.yaml:8:52: obstacles[0].size_m[1]: expected a number in [0.0001, 20] "
            "(metres), found -0.3");
}

TEST(SceneErrors, UnknownKeyListsTheKnownKeysAndSuggestsANearOne) {
  const auto problems = ProblemsOf(R"(name: x
room: {size_m: [4, 3]}
robot: {start: {x_m: 0, y_m: 0}, radius_n: 0.2}
goal: {x_m: 1, y_m: 0}
)");
  ASSERT_EQ(problems.size(), 1u) << JoinLines(problems);
  EXPECT_NE(problems[0].find("t.yaml:3:34: robot.radius_n: unknown key 'radius_n' in robot "
                             "(did you mean 'radius_m'?); known keys: start, radius_m, height_m"),
            std::string::npos)
      << problems[0];
}

TEST(SceneErrors, UnknownKeyMissingItsUnitSuggestsTheKeyWithTheUnit) {
  const auto problems = ProblemsOf(R"(name: x
room: {size_m: [4, 3]}
robot: {start: {x_m: 0, y_m: 0}, limits: {max_rotate_velocity: 1}}
goal: {x_m: 1, y_m: 0}
)");
  ASSERT_EQ(problems.size(), 1u) << JoinLines(problems);
  EXPECT_NE(problems[0].find("(did you mean 'max_rotate_velocity_radps'?"), std::string::npos)
      << problems[0];
}

TEST(SceneErrors, ProblemsAreSortedByPositionAndAllReported) {
  const auto problems = ProblemsOf(R"(name: x
room: {size_m: [4, 3]}
goal: {x_m: 9, y_m: 0}
robot: {start: {x_m: wrong, y_m: 0}, height_m: -1}
expect: {max_cycles: 0, max_collisions: 1.5, goal_reachable: maybe}
)");
  ASSERT_EQ(problems.size(), 6u) << JoinLines(problems);
  EXPECT_TRUE(AnyContains(problems, "t.yaml:3:7:", "goal: expected the goal inside"));
  EXPECT_TRUE(AnyContains(problems, "t.yaml:4:", "robot.start.x_m: expected a number"));
  EXPECT_TRUE(AnyContains(problems, "t.yaml:4:", "robot.height_m"));
  EXPECT_TRUE(
      AnyContains(problems, "t.yaml:5:", "expect.max_cycles: expected an integer in [1, 200]"));
  EXPECT_TRUE(AnyContains(problems, "t.yaml:5:", "expect.max_collisions"));
  EXPECT_TRUE(AnyContains(problems, "t.yaml:5:", "expect.goal_reachable: expected true or false"));
  EXPECT_TRUE(std::is_sorted(problems.begin(), problems.end(), [](const auto& a, const auto& b) {
    auto line = [](const std::string& p) { return std::stoi(p.substr(p.find(':') + 1)); };
    return line(a) < line(b);
  }));
}

TEST(SceneErrors, WhatJoinsTheProblemsOnePerLine) {
  try {
    ParseScene(
        "name: x\nroom: {size_m: [0, 0]}\nrobot: {start: {x_m: 0, y_m: 0}}\n"
        "goal: {x_m: 0, y_m: 0}\n",
        "t.yaml");
    FAIL() << "no SceneError";
  } catch (const SceneError& e) {
    ASSERT_EQ(e.problems().size(), 2u);
    EXPECT_EQ(std::string(e.what()), e.problems()[0] + "\n" + e.problems()[1]);
  }
}

TEST(SceneErrors, MissingKeyPointsAtItsParentMap) {
  const auto problems = ProblemsOf(R"(name: x
room: {size_m: [4, 3]}
robot:
  radius_m: 0.2
goal: {x_m: 1, y_m: 0}
)");
  ASSERT_EQ(problems.size(), 1u) << JoinLines(problems);
  EXPECT_NE(problems[0].find("t.yaml:4:3: robot.start: missing required key 'start' in robot"),
            std::string::npos)
      << problems[0];
}

TEST(SceneErrors, EmptyValueIsReportedAtItsKey) {
  const auto problems = ProblemsOf(R"(name: x
room: {size_m: [4, 3]}
robot: {start: {x_m: 0, y_m: 0}}
goal:
  x_m:
  y_m: 0
)");
  ASSERT_EQ(problems.size(), 1u) << JoinLines(problems);
  EXPECT_NE(problems[0].find("t.yaml:5:3: goal.x_m: expected a number (metres), found nothing"),
            std::string::npos)
      << problems[0];
}

TEST(SceneErrors, GeometryChecks) {
  // Goal inside an obstacle, obstacle through the wall, robot against the wall.
  const auto problems = ProblemsOf(R"(name: x
room: {size_m: [4, 3], walls: {thickness_m: 0.1}}
robot: {start: {x_m: -1.8, y_m: 0}}
goal: {x_m: 1, y_m: 0}
obstacles:
  - {shape: cylinder, position_m: [1, 0.05], radius_m: 0.1, length_m: 0.3}
  - {shape: cylinder, position_m: [0, 1.3], yaw_deg: 90, radius_m: 0.05, length_m: 0.4, lying: true}
)");
  ASSERT_EQ(problems.size(), 3u) << JoinLines(problems);
  EXPECT_TRUE(AnyContains(problems, "t.yaml:3:", "robot.start: expected the robot"));
  EXPECT_TRUE(AnyContains(problems, "t.yaml:4:", "goal: expected the goal on free floor"));
  EXPECT_TRUE(
      AnyContains(problems, "t.yaml:7:", "obstacles[1].position_m: expected the footprint"));
}

TEST(SceneErrors, GeometryIsCheckedDespiteUnrelatedErrors) {
  const auto problems = ProblemsOf(R"(name: x
room: {size_m: [4, 3], floor: {texture: parquet}}
robot: {start: {x_m: 0, y_m: 0}}
goal: {x_m: 5, y_m: 0}
)");
  ASSERT_EQ(problems.size(), 2u) << JoinLines(problems);
  EXPECT_TRUE(
      AnyContains(problems, "t.yaml:2:", "room.floor.texture: expected one of carpet, tile"));
  EXPECT_TRUE(AnyContains(problems, "t.yaml:4:", "goal: expected the goal inside"));
}

TEST(SceneErrors, CameraOffTheTopPlateAndDuplicateNames) {
  const auto problems = ProblemsOf(R"(name: x
room: {size_m: [4, 3]}
robot: {start: {x_m: -1, y_m: 0}}
camera: {forward_m: 0.5}
goal: {x_m: 1, y_m: 0}
obstacles:
  - {shape: sphere, name: ball, position_m: [0, 1], radius_m: 0.1}
  - {shape: sphere, name: ball, position_m: [0, -1], radius_m: 0.1}
)");
  ASSERT_EQ(problems.size(), 2u) << JoinLines(problems);
  EXPECT_TRUE(AnyContains(problems, "t.yaml:4:", "camera.forward_m"));
  EXPECT_TRUE(AnyContains(problems, "t.yaml:8:", "obstacles[1].name: expected a unique"));
}

TEST(SceneErrors, SecondYamlDocumentIsAnError) {
  const auto problems = ProblemsOf(std::string(kMinimalScene) + "---\nname: y\n");
  ASSERT_EQ(problems.size(), 1u) << JoinLines(problems);
  EXPECT_NE(problems[0].find("expected one YAML document, found 2"), std::string::npos);
}

TEST(SceneLoad, MissingFileNamesTheFile) {
  const std::filesystem::path missing = kBadScenesDir / "does_not_exist.yaml";
  try {
    LoadScene(missing);
    FAIL() << "no SceneError";
  } catch (const SceneError& e) {
    ASSERT_EQ(e.problems().size(), 1u);
    EXPECT_NE(e.problems()[0].find(missing.string()), std::string::npos) << e.what();
    EXPECT_NE(e.problems()[0].find("no such file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadScene(kBadScenesDir), SceneError) << "a directory is not a scene file";
}

TEST(SceneLoad, RecordsTheSourceFile) {
  const std::filesystem::path path =
      std::filesystem::path(FBN_SOURCE_DIR) / "scenes" / "paper_room.yaml";
  const Scene s = LoadScene(path);
  EXPECT_EQ(s.source, path);
  EXPECT_EQ(s.name, "paper_room");
}

TEST(SceneDocs, AnnotatedExampleParses) {
  std::ifstream in(std::filesystem::path(FBN_SOURCE_DIR) / "docs" / "scene-format.md");
  std::stringstream doc;
  doc << in.rdbuf();
  const std::string text = doc.str();
  const std::string open = "## Annotated example\n\n```yaml\n";
  const auto begin = text.find(open);
  ASSERT_NE(begin, std::string::npos);
  const auto end = text.find("```", begin + open.size());
  ASSERT_NE(end, std::string::npos);
  const std::string example = text.substr(begin + open.size(), end - begin - open.size());
  Scene s;
  ASSERT_NO_THROW(s = ParseScene(example, "docs/scene-format.md")) << example;
  EXPECT_EQ(s.name, "paper_room");
  EXPECT_EQ(s.obstacles.size(), 3u);
  EXPECT_NEAR(s.camera.tilt_rad, 30.0 * kRadPerDeg, kTightTol);
}

/// One expectation of a corpus file: the file line and a text the same problem must contain.
struct Expectation {
  int line = 0;
  std::string text;
};

/// Parses the first line "# expect: LINE: TEXT[; LINE: TEXT]…".
std::vector<Expectation> ReadExpectations(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  const std::string prefix = "# expect: ";
  if (first.rfind(prefix, 0) != 0) return {};
  std::vector<Expectation> out;
  std::stringstream items(first.substr(prefix.size()));
  std::string item;
  while (std::getline(items, item, ';')) {
    const auto colon = item.find(':');
    if (colon == std::string::npos) return {};
    Expectation e;
    e.line = std::stoi(item.substr(0, colon));
    e.text = item.substr(colon + 1);
    e.text.erase(0, e.text.find_first_not_of(' '));
    out.push_back(e);
  }
  return out;
}

std::vector<std::filesystem::path> BadScenes() {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(kBadScenesDir)) {
    if (entry.path().extension() == ".yaml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(SceneCorpus, HasEnoughFiles) { EXPECT_GE(BadScenes().size(), kMinBadScenes); }

class BadSceneTest : public ::testing::TestWithParam<std::filesystem::path> {};

TEST_P(BadSceneTest, ReportsWhatItsFirstLineExpects) {
  const std::filesystem::path& path = GetParam();
  const std::vector<Expectation> expectations = ReadExpectations(path);
  ASSERT_FALSE(expectations.empty()) << path << ": first line must be '# expect: LINE: TEXT'";
  std::vector<std::string> problems;
  try {
    LoadScene(path);
  } catch (const SceneError& e) {
    problems = e.problems();
    EXPECT_EQ(std::string(e.what()) + "\n", JoinLines(problems));
  }
  ASSERT_FALSE(problems.empty()) << path << " loaded without a SceneError";
  EXPECT_EQ(problems.size(), expectations.size()) << JoinLines(problems);
  for (const Expectation& e : expectations) {
    const std::string where = path.string() + ":" + std::to_string(e.line) + ":";
    EXPECT_TRUE(AnyContains(problems, where, e.text))
        << "expected a problem at " << where << " containing '" << e.text << "', got:\n"
        << JoinLines(problems);
  }
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadSceneTest, ::testing::ValuesIn(BadScenes()),
                         [](const ::testing::TestParamInfo<std::filesystem::path>& file) {
                           return file.param.stem().string();
                         });

}  // namespace
}  // namespace fbn::sim
