// One scene, three ways, one outcome: scenes/paper_room.yaml through
//   1. fbn run (the navigator, the simulator backend, ground-truth scoring),
//   2. fbn navigate --camera sim:S --robot sim:S (the HAL in one process),
//   3. hardware in the loop: fbn b12-emulator --camera-bind and fbn navigate --robot b12:PTY
//      --camera remote:tcp://... (the real serial driver, a pseudo-terminal and a socket).
// All three reach the goal with 0 collisions (the simulator's ground truth); the first two give
// the same cycles and path length to the last digit; the HIL run is within kHilCycleTolerance
// cycles and kHilPathTolerance of their path length.
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/robot/fbn_process.h"
#include "tests/robot/link_processes.h"
#include "tests/robot/promise.h"

namespace {

namespace fs = std::filesystem;
using fbn::test::AwaitEndpoint;
using fbn::test::FbnProcess;
using fbn::test::ParsePrintedGroundTruth;
using fbn::test::ProcessEnd;
using fbn::test::RunFbnLimited;
using fbn::test::ScratchDir;

const std::string kScene = FBN_SOURCE_DIR "/scenes/paper_room.yaml";
/// The paper room's goal, 5 m ahead of the start, in the start frame.
const std::string kGoalInStartFrame = "5,0";
/// fbn run aims at half the scene's goal radius (robot/eval/scene_run.cc); so do these runs.
const std::string kNavigatorGoalRadius_m = "0.125";
/// expect.goal_radius_m and expect.max_cycles of the scene: the run succeeds within this.
constexpr double kSceneGoalRadius_m = 0.25;
const std::string kSceneMaxCycles = "20";
constexpr int kHilCycleTolerance = 1;
constexpr double kHilPathTolerance = 0.10;
/// Wall-clock bounds: the simulated runs take about a second, the HIL run about a minute of real
/// motion.
constexpr double kSimulatedRun_s = 300.0;
constexpr double kHilRun_s = 600.0;

nlohmann::json ReadJson(const fs::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

struct Outcome {
  int cycles = -1;
  double path_length_m = -1.0;
  double goal_distance_m = -1.0;
  int collisions = -1;
};

Outcome RunInSimulator(const fs::path& dir) {
  const ProcessEnd end =
      RunFbnLimited({"run", kScene, "--out", "run", "--no-panels"}, kSimulatedRun_s, dir);
  EXPECT_EQ(end.exit_code, 0) << end.Describe();
  const nlohmann::json m = ReadJson(dir / "run" / "metrics.json");
  return {m["cycles"], m["path_length_m"], m["final_distance_to_goal_m"], m["collisions"]};
}

Outcome NavigateInSimulator(const fs::path& dir) {
  const std::string sim = "sim:" + kScene;
  const ProcessEnd end = RunFbnLimited(
      {"navigate", "--camera", sim, "--robot", sim, "--goal", kGoalInStartFrame, "--goal-radius",
       kNavigatorGoalRadius_m, "--max-cycles", kSceneMaxCycles, "--no-panels", "--out", "nav"},
      kSimulatedRun_s, dir);
  EXPECT_EQ(end.exit_code, 0) << end.Describe();
  const nlohmann::json m = ReadJson(dir / "nav" / "metrics.json");
  const nlohmann::json& truth = m["ground_truth"];
  return {m["cycles"], truth["path_length_m"], truth["final_distance_to_goal_m"],
          truth["collisions"]};
}

Outcome NavigateHardwareInTheLoop(const fs::path& dir) {
  const std::string link = (dir / "b12").string();
  FbnProcess emulator(
      {"b12-emulator", "--link", link, "--scene", kScene, "--camera-bind", "tcp://127.0.0.1:0"},
      dir);
  const std::optional<std::string> camera = AwaitEndpoint(emulator, "b12-emulator: camera");
  if (!camera) {
    ADD_FAILURE() << "the emulator printed no camera endpoint:\n" << emulator.output();
    return {};
  }
  const ProcessEnd nav = RunFbnLimited(
      {"navigate", "--robot", "b12:" + link, "--camera", "remote:" + *camera, "--camera-model",
       kScene, "--goal", kGoalInStartFrame, "--goal-radius", kNavigatorGoalRadius_m, "--max-cycles",
       kSceneMaxCycles, "--no-panels", "--out", "hil"},
      kHilRun_s, dir);
  EXPECT_EQ(nav.exit_code, 0) << nav.Describe();
  emulator.Signal(SIGINT);
  // Wait's limit counts from the emulator's start.
  const ProcessEnd emulated = emulator.Wait(2.0 * fbn::test::kServerStart_s + kHilRun_s);
  EXPECT_EQ(emulated.exit_code, 0) << emulated.Describe();
  const std::optional<fbn::test::PrintedGroundTruth> truth =
      ParsePrintedGroundTruth(emulated.output);
  if (!truth) {
    ADD_FAILURE() << "no ground truth from the emulator:\n" << emulated.output;
    return {};
  }
  const nlohmann::json m = ReadJson(dir / "hil" / "metrics.json");
  return {m["cycles"], truth->path_length_m, truth->goal_distance_m, truth->collisions};
}

void ExpectGoalWithoutCollision(const Outcome& o, const char* way) {
  EXPECT_GE(o.goal_distance_m, 0.0) << way;
  EXPECT_LE(o.goal_distance_m, kSceneGoalRadius_m) << way;
  EXPECT_EQ(o.collisions, 0) << way;
}

TEST(OneSceneThreeWays, PaperRoomReachesTheGoalTheSameWayRunNavigateAndHardwareInTheLoop) {
  ScratchDir dir("three_ways");
  const Outcome run = RunInSimulator(dir.path());
  const Outcome nav = NavigateInSimulator(dir.path());
  const Outcome hil = NavigateHardwareInTheLoop(dir.path());
  std::printf(
      "fbn run:       %d cycles, path %.17g m, %.4f m from the goal, %d collisions\n"
      "fbn navigate:  %d cycles, path %.17g m, %.4f m from the goal, %d collisions\n"
      "HIL:           %d cycles, path %.4f m (%+.1f %%), %.4f m from the goal, %d collisions\n",
      run.cycles, run.path_length_m, run.goal_distance_m, run.collisions, nav.cycles,
      nav.path_length_m, nav.goal_distance_m, nav.collisions, hil.cycles, hil.path_length_m,
      100.0 * (hil.path_length_m / run.path_length_m - 1.0), hil.goal_distance_m, hil.collisions);
  ExpectGoalWithoutCollision(run, "fbn run");
  ExpectGoalWithoutCollision(nav, "fbn navigate sim:");
  ExpectGoalWithoutCollision(hil, "hardware in the loop");
  EXPECT_EQ(nav.cycles, run.cycles);
  EXPECT_EQ(nav.path_length_m, run.path_length_m);  // to the last digit
  EXPECT_LE(std::abs(hil.cycles - run.cycles), kHilCycleTolerance);
  EXPECT_LE(std::abs(hil.path_length_m - run.path_length_m), kHilPathTolerance * run.path_length_m);
}

}  // namespace
