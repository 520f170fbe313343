// The scene limits of sim/scene.h: the parser rejects what the simulator could not load, with
// FILE:LINE, and everything it accepts at the limits loads (world, grids, renderer). Also the
// parser's own robustness: keys looked up without yaml-cpp's throwing zombie nodes, explicitly
// tagged numbers, a token no document can start with.
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/camera_mount.h"
#include "sim/occupancy_grid.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/world.h"

namespace fbn::sim {
namespace {

/// A parse must end this fast whatever the input (a stray ',' used to loop for ever).
constexpr double kMaxParseTime_s = 1.0;

std::vector<std::string> ProblemsOf(const std::string& yaml_text) {
  try {
    ParseScene(yaml_text, "t.yaml");
  } catch (const SceneError& e) {
    return e.problems();
  }
  ADD_FAILURE() << "no SceneError for:\n" << yaml_text;
  return {};
}

std::string Joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

/// A valid scene; `extra` is appended at the top level (line 6 on).
std::string SceneWith(const std::string& extra, const std::string& room = "{size_m: [7, 5]}") {
  return "name: t\nroom: " + room +
         "\nrobot:\n  start: {x_m: -2.5, y_m: 0}\ngoal: {x_m: 2.5, y_m: 0}\n" + extra;
}

/// Expects exactly one problem, at `line`, naming `key` and containing `text`.
void ExpectOneProblem(const std::string& yaml, int line, const std::string& key,
                      const std::string& text = "") {
  const std::vector<std::string> problems = ProblemsOf(yaml);
  ASSERT_EQ(problems.size(), 1u) << Joined(problems) << "for\n" << yaml;
  EXPECT_EQ(problems[0].rfind("t.yaml:" + std::to_string(line) + ":", 0), 0u) << problems[0];
  EXPECT_NE(problems[0].find(key), std::string::npos) << problems[0];
  EXPECT_NE(problems[0].find(text), std::string::npos) << problems[0];
}

TEST(SceneKeys, LightWithoutTypeIsReportedAtItsLine) {
  ExpectOneProblem(SceneWith("lights:\n  - {type: ambient}\n  - {intensity: 0.5}\n"), 8,
                   "lights[1].type", "missing required key 'type'");
}

TEST(SceneKeys, ObstacleWithoutShapeIsReportedAtItsLine) {
  ExpectOneProblem(SceneWith("obstacles:\n  - {position_m: [0, 1], size_m: [0.3, 0.3, 0.3]}\n"), 7,
                   "obstacles[0].shape", "missing required key 'shape'");
}

TEST(SceneKeys, NonScalarTypeAndShapeAreReportedAtTheirLines) {
  ExpectOneProblem(SceneWith("lights:\n  - {type: [ambient]}\n"), 7, "lights[0].type",
                   "expected one of ambient, directional, point");
  ExpectOneProblem(SceneWith("obstacles:\n  - {shape: {box: 1}, position_m: [0, 1], "
                             "size_m: [0.3, 0.3, 0.3]}\n"),
                   7, "obstacles[0].shape", "expected one of box, cylinder, sphere");
}

class TaggedNumber : public ::testing::TestWithParam<const char*> {};

TEST_P(TaggedNumber, IsRefusedWhereANumberBelongs) {
  ExpectOneProblem(
      "name: t\nroom: {size_m: [7, 5]}\nrobot:\n  start: {x_m: -2.5, y_m: 0}\n"
      "goal: {x_m: " +
          std::string(GetParam()) + " 2.5, y_m: 0}\n",
      5, "goal.x_m", "expected a number");
}

INSTANTIATE_TEST_SUITE_P(Tags, TaggedNumber,
                         ::testing::Values("!!seq", "!!float", "!!str", "!", "!local", "!<?>",
                                           "&a !<?>", "!<?> &a", "!!int"));

TEST(SceneValues, AnchorsAndAliasesOfPlainNumbersAreNumbers) {
  const Scene scene = ParseScene(SceneWith("", "{size_m: [&w 7, *w]}"), "t.yaml");
  EXPECT_EQ(scene.room.size_x_m, 7.0);
  EXPECT_EQ(scene.room.size_y_m, 7.0);
}

TEST(SceneSyntax, ATokenNoDocumentCanStartWithIsASyntaxErrorAtOnce) {
  for (const std::string text : {",", "\n,\n", "name: x\n---\n,", "]"}) {
    const auto start = std::chrono::steady_clock::now();
    const std::vector<std::string> problems = ProblemsOf(text);
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(elapsed_s, kMaxParseTime_s) << text;
    ASSERT_FALSE(problems.empty()) << text;
    EXPECT_NE(problems[0].find("YAML syntax error"), std::string::npos) << Joined(problems);
  }
}

TEST(SceneSyntax, DocumentsAreStillCounted) {
  const std::vector<std::string> problems = ProblemsOf(SceneWith("---\na: 1\n---\nb: 2\n"));
  ASSERT_EQ(problems.size(), 1u) << Joined(problems);
  EXPECT_NE(problems[0].find("expected one YAML document, found 3"), std::string::npos);
}

TEST(SceneValues, StringsMustBeUtf8) {
  // 0xFF never occurs in UTF-8; C0 80 is an overlong NUL; ED A0 80 a surrogate; F4 90 80 80 is
  // above U+10FFFF; E2 82 is a sequence cut short.
  for (const std::string bad :
       {"\xFF", "a\xC0\x80", "\xED\xA0\x80", "\xF4\x90\x80\x80", "\xE2\x82"}) {
    ExpectOneProblem("name: \"x" + bad +
                         "\"\nroom: {size_m: [7, 5]}\nrobot:\n  start: {x_m: "
                         "-2.5, y_m: 0}\ngoal: {x_m: 2.5, y_m: 0}\n",
                     1, "name", "expected UTF-8 text");
  }
  const Scene scene = ParseScene(
      SceneWith("description: \"caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\xA4\x96\"\n"), "t.yaml");
  EXPECT_EQ(scene.description, "caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\xA4\x96");
}

TEST(SceneLimits, ResolutionsAreOneSharedList) {
  for (const Resolution& r : kSupportedResolutions) {
    EXPECT_TRUE(IsSupportedResolution(r.width_px, r.height_px));
  }
  EXPECT_FALSE(IsSupportedResolution(641, 480));
  EXPECT_FALSE(IsSupportedResolution(100000, 100000));
  EXPECT_EQ(SupportedResolutionsText(), "160x120, 320x240, 640x480");
}

/// One value beyond a limit: the extra top-level YAML, the line and key of the problem.
struct BeyondLimit {
  std::string extra;
  std::string room;
  int line;
  std::string key;
};

class SceneBeyondLimit : public ::testing::TestWithParam<BeyondLimit> {};

TEST_P(SceneBeyondLimit, IsReportedAtItsLine) {
  const BeyondLimit& b = GetParam();
  ExpectOneProblem(SceneWith(b.extra, b.room.empty() ? "{size_m: [7, 5]}" : b.room), b.line, b.key);
}

const std::string kLargeRoom = "{size_m: [20.001, 5]}";
INSTANTIATE_TEST_SUITE_P(
    Limits, SceneBeyondLimit,
    ::testing::Values(
        BeyondLimit{"", kLargeRoom, 2, "room.size_m[0]"},
        BeyondLimit{"", "{size_m: [7, 5], floor: {tile_size_m: 1.5}}", 2, "room.floor.tile_size_m"},
        BeyondLimit{"", "{size_m: [7, 5], walls: {height_m: 25}}", 2, "room.walls.height_m"},
        BeyondLimit{"lights: [{type: point, position_m: [0, 0, 1e30]}]", "", 6,
                    "lights[0].position_m[2]"},
        BeyondLimit{"obstacles: [{shape: box, position_m: [0, 1], size_m: [0.3, 0.3, 1e300]}]", "",
                    6, "obstacles[0].size_m[2]"},
        BeyondLimit{"obstacles: [{shape: sphere, position_m: [0, 1], radius_m: 1e-9}]", "", 6,
                    "obstacles[0].radius_m"},
        BeyondLimit{"obstacles: [{shape: sphere, position_m: [0, 1], radius_m: 0.1, "
                    "pattern_scale_m: 1e-300}]",
                    "", 6, "obstacles[0].pattern_scale_m"},
        BeyondLimit{"obstacles: [{shape: sphere, position_m: [0, 1], radius_m: 0.1, "
                    "mass_kg: 1e-9}]",
                    "", 6, "obstacles[0].mass_kg"},
        BeyondLimit{"camera: {height_m: 1e9}", "", 6, "camera.height_m"},
        BeyondLimit{"noise: {image_sigma: 1e9}", "", 6, "noise.image_sigma"},
        BeyondLimit{"noise: {odometry: {translation_sigma_m: 1e300}}", "", 6,
                    "noise.odometry.translation_sigma_m"},
        BeyondLimit{"expect: {max_cycles: 2147483647}", "", 6, "expect.max_cycles"},
        BeyondLimit{"expect: {goal_radius_m: 1e300}", "", 6, "expect.goal_radius_m"}));

TEST(SceneLimits, RobotLimitsAreReportedAtTheirLines) {
  const std::vector<std::string> problems = ProblemsOf(
      "name: t\nroom: {size_m: [7, 5]}\nrobot:\n  start: {x_m: -2.5, y_m: 0}\n"
      "  mass_kg: 1e-12\n  height_m: 1e300\n"
      "  limits: {max_translate_velocity_mps: 1e300, translate_acceleration_mps2: 100,\n"
      "           max_rotate_velocity_radps: 1e9, rotate_acceleration_radps2: 1e9}\n"
      "goal: {x_m: 2.5, y_m: 0}\n");
  ASSERT_EQ(problems.size(), 6u) << Joined(problems);
  const char* const keys[] = {"robot.mass_kg",
                              "robot.height_m",
                              "robot.limits.max_translate_velocity_mps",
                              "robot.limits.translate_acceleration_mps2",
                              "robot.limits.max_rotate_velocity_radps",
                              "robot.limits.rotate_acceleration_radps2"};
  const int lines[] = {5, 6, 7, 7, 8, 8};
  for (std::size_t i = 0; i < problems.size(); ++i) {
    EXPECT_EQ(problems[i].rfind("t.yaml:" + std::to_string(lines[i]) + ":", 0), 0u) << problems[i];
    EXPECT_NE(problems[i].find(keys[i]), std::string::npos) << problems[i];
  }
}

TEST(SceneLimits, RobotNarrowerThanTheNavigatorsMemoryCellIsRefused) {
  // fbn run failed in the navigator's enclosure test for a robot of 2 cm radius.
  for (const char* radius : {"0.02", "0.0001", "1.5"}) {
    ExpectOneProblem(
        "name: t\nroom: {size_m: [7, 5]}\nrobot:\n  start: {x_m: -2.5, y_m: 0}\n"
        "  radius_m: " +
            std::string(radius) + "\ncamera: {forward_m: 0}\ngoal: {x_m: 2.5, y_m: 0}\n",
        5, "robot.radius_m", "expected a number in [0.05, 1]");
  }
}

/// kMaxObstacles small spheres on a grid in a 20 m × 2 m strip, and kMaxLights lights.
std::string SceneAtTheLimits(int obstacle_count) {
  std::string yaml =
      "name: limits\nroom: {size_m: [20, 2], floor: {tile_size_m: 1.0}, walls: {height_m: 20}}\n"
      "robot:\n  start: {x_m: -9.5, y_m: 0}\n  limits: {max_translate_velocity_mps: 2, "
      "translate_acceleration_mps2: 2.5, max_rotate_velocity_radps: 7.5, "
      "rotate_acceleration_radps2: 15}\ngoal: {x_m: 9.5, y_m: 0}\n"
      "noise: {image_sigma: 255, odometry: {translation_sigma_m: 1, rotation_sigma_rad: 1}}\n"
      "expect: {max_cycles: 200, goal_radius_m: 20}\nlights:\n";
  for (int i = 0; i < kMaxLights; ++i) {
    yaml += "  - {type: point, position_m: [" + std::to_string(i - 8) + ", 0, 20]}\n";
  }
  yaml += "obstacles:\n";
  constexpr int kColumns = 62;
  for (int i = 0; i < obstacle_count; ++i) {
    const double x_m = -8.9 + 0.29 * (i % kColumns);
    const double y_m = -0.6 + 0.4 * (i / kColumns);
    yaml += "  - {shape: sphere, position_m: [" + std::to_string(x_m) + ", " + std::to_string(y_m) +
            "], radius_m: 0.1, mass_kg: 0.001}\n";
  }
  return yaml;
}

TEST(SceneLimits, OneObstacleTooManyIsReportedAtIt) {
  const std::vector<std::string> problems = ProblemsOf(SceneAtTheLimits(kMaxObstacles + 1));
  ASSERT_EQ(problems.size(), 1u) << Joined(problems);
  EXPECT_NE(problems[0].find("obstacles[246]: expected at most 246 obstacles"), std::string::npos)
      << problems[0];
  EXPECT_NE(problems[0].find("found 247"), std::string::npos) << problems[0];
}

TEST(SceneLimits, ASceneAtEveryLimitLoadsAndRenders) {
  const Scene scene = ParseScene(SceneAtTheLimits(kMaxObstacles), "limits.yaml");
  ASSERT_EQ(scene.obstacles.size(), static_cast<std::size_t>(kMaxObstacles));
  ASSERT_EQ(scene.lights.size(), static_cast<std::size_t>(kMaxLights));
  World world(scene);
  EXPECT_EQ(world.obstacle_poses_W().size(), scene.obstacles.size());
  const OccupancyGrid grid = MakeOccupancyGrid(scene, 0.01, scene.robot.radius_m);
  EXPECT_EQ(grid.cols(), 2000);
  EXPECT_NO_THROW(CheckRenderable(scene, {}));
  Renderer renderer(scene);
  const RenderedFrame frame =
      renderer.Render(CameraInWorld(scene.robot.start, scene.camera), world.obstacle_poses_W(), 1);
  EXPECT_EQ(frame.labels.cols, scene.camera.width_px);
}

TEST(RendererChecks, UnsupportedSizesAndOverfullScenesAreRefusedWithoutAContext) {
  const Scene scene = ParseScene(SceneWith(""), "t.yaml");
  EXPECT_THROW(CheckRenderable(scene, {.width_px = 100000, .height_px = 100000}),
               std::invalid_argument);
  EXPECT_THROW(Renderer(scene, {.width_px = 100000, .height_px = 100000}), std::invalid_argument);
  EXPECT_THROW(Renderer(scene, {.width_px = 641, .height_px = 480}), std::invalid_argument);
  Scene overfull = scene;
  overfull.obstacles.resize(kMaxObstacles + 1);
  for (std::size_t i = 0; i < overfull.obstacles.size(); ++i) {
    overfull.obstacles[i].id = static_cast<int>(i) + 1;
  }
  EXPECT_THROW(CheckRenderable(overfull, {}), std::invalid_argument);
  Scene noisy = scene;
  noisy.noise.image_sigma = 1e9;
  EXPECT_THROW(CheckRenderable(noisy, {}), std::invalid_argument);
  EXPECT_NO_THROW(CheckRenderable(scene, {}));
}

}  // namespace
}  // namespace fbn::sim
