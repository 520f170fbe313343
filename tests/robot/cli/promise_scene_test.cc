// The promise of docs/cli.md for scenes, motions and the options that change them (issue 17,
// items 1, 8, 9, 10 and 14): a resolution no scene file allows, a motion beyond the script limits,
// a light without a type, an obstacle without a shape, more obstacles than labels.png can tell
// apart, a seed that does not fit, an empty --motion and an explicitly tagged number all exit 2
// at once, naming what and where, within the promise's time and memory, leaving nothing behind;
// the longest motions the limits allow finish.
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/robot/fbn_process.h"
#include "tests/robot/promise.h"

namespace {

namespace fs = std::filesystem;
using fbn::test::ExpectBadInput;
using fbn::test::FreshTestDir;
using fbn::test::kPromiseMemory_MB;
using fbn::test::kPromiseTime_s;
using fbn::test::ProcessEnd;
using fbn::test::RunFbnLimited;
using fbn::test::ScratchDir;
using fbn::test::TreeListing;

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;

const std::string kScene = FBN_SOURCE_DIR "/scenes/empty_room.yaml";
const std::string kSupportedSizes = "160x120, 320x240, 640x480";

/// The commands that take --resolution and --seed, each with its other required arguments and
/// an output folder "out" that must never appear.
std::vector<std::vector<std::string>> SceneCommands() {
  return {{"render", kScene, "--out", "out"},
          {"simulate", kScene, "--script", "translate 0.1", "--out", "out"},
          {"run", kScene, "--quiet", "--out", "out"}};
}

std::vector<std::string> With(std::vector<std::string> args, const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

TEST(Promise, Item01_ResolutionNoSceneFileAllowsIsBadInput) {
  const ScratchDir scratch("item01");
  for (const std::vector<std::string>& command : SceneCommands()) {
    for (const char* size : {"100000x100000", "20000x15000", "641x480", "320x241"}) {
      ExpectBadInput(With(command, {"--resolution", size}), scratch.path(),
                     {"--resolution", kSupportedSizes, size});
    }
    for (const char* text : {"99999999999x1", "0x0", "-320x240", "320x", "x240", "320*240"}) {
      ExpectBadInput(With(command, {"--resolution", text}), scratch.path(),
                     {"--resolution", "WIDTHxHEIGHT", text});
    }
  }
}

TEST(Promise, Item08_MotionsBeyondTheScriptLimitsAreBadInput) {
  const ScratchDir scratch("item08");
  struct Case {
    std::string script;
    std::string column;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"translate 1e308", "column 11", "a distance of at most 30 m"},
      {"rotate 1e308deg", "column 8", "an angle of at most 3600 deg"},
      {"wait 1e308", "column 6", "a duration in [0, 60] s"},
      {"wait 100000", "column 6", "a duration in [0, 60] s"},
      {"translate 0.1; translate -31", "motion step 2 (column 26)", "at most 30 m"}};
  for (const Case& c : cases) {
    const std::vector<std::string> parts = {c.column, c.expected, c.script.substr(0, 6)};
    ExpectBadInput({"render", kScene, "--motion", c.script, "--out", "out"}, scratch.path(),
                   With({"--motion"}, parts));
    ExpectBadInput({"simulate", kScene, "--script", c.script, "--out", "out"}, scratch.path(),
                   With({"--script"}, parts));
    ExpectBadInput({"drive", "--robot", "sim:" + kScene, c.script}, scratch.path(), parts);
  }
  for (const char* timeout : {"1e308", "601", "0", "-1", "nan"}) {
    ExpectBadInput({"drive", "--robot", "sim:" + kScene, "--step-timeout", timeout, "wait 1"},
                   scratch.path(), {"--step-timeout"});
  }
}

TEST(Promise, Item08_TheLongestStepsTheLimitsAllowFinish) {
  const ScratchDir scratch("item08_longest");
  // A 20 m strip of open floor: nothing stops the 30 m translate, nothing is near the turn.
  WriteFile(scratch.path() / "strip.yaml",
            "name: strip\nroom: {size_m: [20.0, 2.0]}\nrobot:\n  start: {x_m: -9.5, y_m: 0.0}\n"
            "goal: {x_m: 9.5, y_m: 0.0}\n");
  const std::vector<std::string> args = {"drive",
                                         "--robot",
                                         "sim:strip.yaml",
                                         "--step-timeout",
                                         "600",
                                         "translate 30; "
                                         "rotate -3600deg; wait 60"};
  const ProcessEnd end = RunFbnLimited(args, 2.0 * kPromiseTime_s, scratch.path());
  EXPECT_EQ(end.exit_code, kExitOk) << end.Describe();
  EXPECT_LT(end.wall_time_s, kPromiseTime_s) << end.Describe();
  EXPECT_LT(end.peak_rss_MB, kPromiseMemory_MB) << end.Describe();
  for (const char* step : {"[1/3] done", "[2/3] done", "[3/3] done"}) {
    EXPECT_NE(end.output.find(step), std::string::npos) << end.Describe();
  }
  // 30 m at 0.4 m/s (75.8 s), ten turns at 1.5 rad/s (42.9 s), then the 60 s wait.
  EXPECT_NE(end.output.find("ground truth (20.5000, 0.0000) m"), std::string::npos)
      << end.Describe();
}

TEST(Promise, Item09_LightWithoutTypeIsBadInput) {
  const ScratchDir scratch("item09_light");
  WriteFile(scratch.path() / "light.yaml",
            "name: t\nroom: {size_m: [7.0, 5.0]}\nrobot:\n  start: {x_m: -2.5, y_m: 0.0}\n"
            "goal: {x_m: 2.5, y_m: 0.0}\nlights:\n  - {type: ambient, intensity: 0.4}\n"
            "  - {intensity: 0.6, direction: [0.3, 0.2, -1.0]}\n");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"scene", "check", "light.yaml"},
        std::vector<std::string>{"render", "light.yaml", "--out", "out"}}) {
    ExpectBadInput(args, scratch.path(),
                   {"light.yaml:8:5: lights[1].type: missing required key 'type'"});
  }
}

TEST(Promise, Item09_ObstacleWithoutShapeIsBadInput) {
  const ScratchDir scratch("item09_obstacle");
  WriteFile(scratch.path() / "obstacle.yaml",
            "name: t\nroom: {size_m: [7.0, 5.0]}\nrobot:\n  start: {x_m: -2.5, y_m: 0.0}\n"
            "goal: {x_m: 2.5, y_m: 0.0}\nobstacles:\n"
            "  - {shape: box, position_m: [0.0, -1.0], size_m: [0.3, 0.3, 0.3]}\n"
            "  - {position_m: [0.0, 1.0], size_m: [0.3, 0.3, 0.3]}\n"
            "  - {shape: [box], position_m: [1.0, 1.0], size_m: [0.3, 0.3, 0.3]}\n");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"scene", "check", "obstacle.yaml"},
        std::vector<std::string>{"run", "obstacle.yaml", "--out", "out"}}) {
    ExpectBadInput(args, scratch.path(),
                   {"obstacle.yaml:8:5: obstacles[1].shape: missing required key 'shape'",
                    "obstacle.yaml:9:13: obstacles[2].shape: expected one of box"});
  }
}

TEST(Promise, Item10_MoreObstaclesThanLabelsFailTheCheckNotTheRun) {
  const ScratchDir scratch("item10");
  // 500 small boxes on a grid in a 20 m room; the robot and the goal in a clear middle.
  std::string yaml =
      "name: crowded\nroom: {size_m: [20.0, 20.0]}\nrobot:\n  start: {x_m: 0.0, y_m: 0.0}\n"
      "goal: {x_m: 0.5, y_m: 0.5}\nobstacles:\n";
  int count = 0;
  for (int i = 0; i < 25 && count < 500; ++i) {
    for (int j = 0; j < 25 && count < 500; ++j) {
      const double x_m = -9.6 + 0.8 * i;
      const double y_m = -9.6 + 0.8 * j;
      if (x_m > -1.5 && x_m < 1.5 && y_m > -1.5 && y_m < 1.5) continue;
      yaml += "  - {shape: box, position_m: [" + std::to_string(x_m) + ", " + std::to_string(y_m) +
              "], size_m: [0.2, 0.2, 0.2]}\n";
      ++count;
    }
  }
  ASSERT_EQ(count, 500);
  WriteFile(scratch.path() / "crowded.yaml", yaml);
  // obstacles[246] is the 247th item, on line 7 + 246.
  const std::vector<std::string> named = {"crowded.yaml:253:5: obstacles[246]",
                                          "expected at most 246 obstacles", "found 500"};
  ExpectBadInput({"scene", "check", "crowded.yaml"}, scratch.path(), named);
  ExpectBadInput({"run", "crowded.yaml", "--out", "out"}, scratch.path(), named);
}

TEST(Promise, Item14_SeedThatDoesNotFitIsBadInput) {
  const ScratchDir scratch("item14_seed");
  for (const std::vector<std::string>& command : SceneCommands()) {
    for (const char* seed : {"-1", "18446744073709551616", "1e3", "", " 7", "0x10", "+5"}) {
      ExpectBadInput(With(command, {"--seed", seed}), scratch.path(),
                     {"--seed", "a whole number in [0, 2^64 - 1]"});
    }
  }
}

TEST(Promise, Item14_EmptyMotionIsBadInput) {
  const ScratchDir scratch("item14_motion");
  for (const char* script : {"", " ", ";"}) {
    ExpectBadInput({"render", kScene, "--motion", script, "--out", "out"}, scratch.path(),
                   {"--motion", "motion step 1 (column 1)"});
  }
}

TEST(Promise, Item14_TaggedNumberIsBadInput) {
  const ScratchDir scratch("item14_tag");
  WriteFile(scratch.path() / "tagged.yaml",
            "name: t\nroom: {size_m: [7.0, 5.0]}\nrobot:\n  start: {x_m: !!seq -2.5, y_m: 0.0}\n"
            "goal: {x_m: !<?> 2.5, y_m: 0.0}\n");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"scene", "check", "tagged.yaml"},
        std::vector<std::string>{"render", "tagged.yaml", "--out", "out"}}) {
    ExpectBadInput(args, scratch.path(),
                   {"tagged.yaml:4:16: robot.start.x_m: expected a number (metres), found -2.5 "
                    "tagged !!seq",
                    "tagged.yaml:5:13: goal.x_m: expected a number (metres), found 2.5 with an "
                    "explicit tag"});
  }
}

}  // namespace
