// The navigator's settings on the command line: `fbn navigator defaults` gives a file that runs
// the same as no file; bad files are refused naming file, line and key before anything is
// written; metrics.json records the settings; --odometry-noise sets every scene's odometry noise.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/robot/fbn_process.h"
#include "tests/robot/promise.h"

namespace {

namespace fs = std::filesystem;
using fbn::test::ExpectBadInput;
using fbn::test::ProcessEnd;
using fbn::test::RunFbnLimited;
using fbn::test::ScratchDir;

constexpr int kExitOk = 0;
/// A run of the paper's scene takes seconds; this bounds it (×4 under the sanitizers).
constexpr double kRunTimeLimit_s = 120.0;
/// Without odometry noise the simulated odometry follows the ground truth to within this (wheel
/// slip on contact aside: the paper's scene has none), metres.
constexpr double kNoiseFreeOdometryError_m = 0.01;
/// With 0.05 m/√m and 0.05 rad/√rad of noise over the paper scene's ~6 m and turns, the odometry
/// ends farther than this from the truth, metres.
constexpr double kNoisyOdometryError_m = 0.03;
const std::string kPaperRoom = FBN_SOURCE_DIR "/scenes/paper_room.yaml";

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// metrics.json without the wall-clock figures, which differ between any two runs.
nlohmann::json MetricsWithoutTimes(const fs::path& dir) {
  nlohmann::json m = nlohmann::json::parse(ReadText(dir / "metrics.json"));
  m.erase("wall_time_s");
  m.erase("stage_time_ms");
  for (nlohmann::json& c : m["cycle_metrics"]) c.erase("stage_ms");
  return m;
}

/// Every file of a run folder but metrics.json and report.html (which quote the wall times).
std::set<std::string> Untimed(const fs::path& dir) {
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    if (e.is_regular_file() && rel != "metrics.json" && rel != "report.html") files.insert(rel);
  }
  return files;
}

ProcessEnd Fbn(const std::vector<std::string>& args, const fs::path& dir) {
  return RunFbnLimited(args, kRunTimeLimit_s, dir);
}

TEST(NavigatorDefaults, ARunWithTheDefaultsFileIsTheRunWithout) {
  ScratchDir dir("navigator_defaults_run");
  const ProcessEnd defaults = Fbn({"navigator", "defaults"}, dir.path());
  ASSERT_EQ(defaults.exit_code, kExitOk) << defaults.Describe();
  WriteText(dir.path() / "n.yaml", defaults.output);
  const ProcessEnd check = Fbn({"navigator", "check", "n.yaml"}, dir.path());
  EXPECT_EQ(check.exit_code, kExitOk) << check.Describe();
  EXPECT_NE(check.output.find("n.yaml: ok"), std::string::npos) << check.Describe();

  ASSERT_EQ(Fbn({"run", kPaperRoom, "--quiet", "--out", "plain"}, dir.path()).exit_code, kExitOk);
  ASSERT_EQ(
      Fbn({"run", kPaperRoom, "--quiet", "--navigator", "n.yaml", "--out", "file"}, dir.path())
          .exit_code,
      kExitOk);
  const fs::path plain = dir.path() / "plain", file = dir.path() / "file";
  EXPECT_EQ(MetricsWithoutTimes(plain), MetricsWithoutTimes(file));
  ASSERT_EQ(Untimed(plain), Untimed(file));
  for (const std::string& f : Untimed(plain)) {
    EXPECT_EQ(ReadText(plain / f), ReadText(file / f)) << f << " differs";
  }
  const nlohmann::json settings = MetricsWithoutTimes(plain)["navigator_settings"];
  EXPECT_EQ(settings["planner"], "df");
  EXPECT_EQ(settings["flow"]["pyramid_levels"], 5);
  EXPECT_EQ(settings["clearance_margin_m"], 0.08);
}

TEST(NavigatorDefaults, TheFilesSettingsReachTheRunAndItsMetrics) {
  ScratchDir dir("navigator_settings_run");
  WriteText(dir.path() / "astar.yaml", "planner: astar\nretreat_m: 0.12\n");
  const ProcessEnd run = Fbn(
      {"run", kPaperRoom, "--quiet", "--no-panels", "--navigator", "astar.yaml", "--out", "out"},
      dir.path());
  ASSERT_EQ(run.exit_code, kExitOk) << run.Describe();
  const nlohmann::json m = nlohmann::json::parse(ReadText(dir.path() / "out/metrics.json"));
  EXPECT_EQ(m["planner"], "astar");
  EXPECT_EQ(m["navigator_settings"]["planner"], "astar");
  EXPECT_EQ(m["navigator_settings"]["retreat_m"], 0.12);
  // The scene's expect block sets the cycle budget (paper_room: 20).
  EXPECT_EQ(m["navigator_settings"]["max_cycles"], 20);
}

TEST(NavigatorDefaults, TheBasicMapsDefaultsKeepTheirMargins) {
  ScratchDir dir("navigator_defaults_basic");
  const ProcessEnd basic = Fbn({"navigator", "defaults", "--obstacle-map", "basic"}, dir.path());
  ASSERT_EQ(basic.exit_code, kExitOk) << basic.Describe();
  EXPECT_NE(basic.output.find("\nclearance_margin_m: 0.06\n"), std::string::npos);
  EXPECT_NE(basic.output.find("\nplan_on_checked_obstacles: false\n"), std::string::npos);
}

TEST(NavigatorBadInput, ABadFileIsNamedWithLineAndKeyAndNothingIsWritten) {
  ScratchDir dir("navigator_bad");
  WriteText(dir.path() / "unknown.yaml", "baseline_m: 0.05\ndepht: {max_depth_m: 3}\n");
  WriteText(dir.path() / "type.yaml", "flow:\n  pyramid_levels: many\n");
  WriteText(dir.path() / "range.yaml", "retreat_m: -0.1\n");
  for (const std::string command : {"run", "navigate", "suite"}) {
    std::vector<std::string> args = {command};
    if (command == "navigate") {
      args.insert(args.end(), {"--camera", "sim:" + kPaperRoom, "--robot", "sim:" + kPaperRoom,
                               "--goal", "1,0"});
    } else {
      args.push_back(kPaperRoom);
    }
    for (const auto& [file, parts] : std::vector<std::pair<std::string, std::vector<std::string>>>{
             {"unknown.yaml", {"unknown.yaml:2:1: depht: unknown key (did you mean depth?)"}},
             {"type.yaml", {"type.yaml:2:19: flow.pyramid_levels: expected a whole number"}},
             {"range.yaml", {"range.yaml:1:1: retreat_m: must be >= 0, is -0.1"}}}) {
      std::vector<std::string> a = args;
      a.insert(a.end(), {"--navigator", file, "--out", "out"});
      ExpectBadInput(a, dir.path(), parts);
    }
  }
  ExpectBadInput({"navigator", "check", "unknown.yaml", "range.yaml"}, dir.path(),
                 {"unknown.yaml:2:1: depht", "range.yaml:1:1: retreat_m"});
  ExpectBadInput({"run", kPaperRoom, "--navigator", "/nonexistent/n.yaml", "--out", "out"},
                 dir.path(), {"/nonexistent/n.yaml", "no such file"});
  ExpectBadInput(
      {"run", kPaperRoom, "--navigator", "range.yaml", "--obstacle-map", "basic", "--out", "out"},
      dir.path(), {"--obstacle-map", "excludes", "--navigator"});
}

/// The distance between the run's final odometry and its final ground truth, metres.
double OdometryError_m(const fs::path& out) {
  const nlohmann::json m = nlohmann::json::parse(ReadText(out / "metrics.json"));
  const nlohmann::json& truth = m["final_ground_truth_W"];
  const nlohmann::json& odometry = m["final_odometry_W"];
  return std::hypot(truth["x_m"].get<double>() - odometry["x_m"].get<double>(),
                    truth["y_m"].get<double>() - odometry["y_m"].get<double>());
}

TEST(OdometryNoise, TheOptionSetsTheScenesOdometryNoise) {
  ScratchDir dir("odometry_noise");
  for (const auto& [noise, out] : {std::pair{"0,0", "clean"}, std::pair{"0.05,0.05", "noisy"}}) {
    const ProcessEnd run =
        Fbn({"run", kPaperRoom, "--quiet", "--no-panels", "--odometry-noise", noise, "--out", out},
            dir.path());
    ASSERT_EQ(run.exit_code, kExitOk) << run.Describe();
  }
  EXPECT_LT(OdometryError_m(dir.path() / "clean"), kNoiseFreeOdometryError_m);
  EXPECT_GT(OdometryError_m(dir.path() / "noisy"), kNoisyOdometryError_m);
  for (const std::string bad : {"0.02", "0.02,", "-1,0", "2,0", "a,b", "0.02,0.02,0.02"}) {
    ExpectBadInput({"run", kPaperRoom, "--odometry-noise", bad, "--out", "out"}, dir.path(),
                   {"--odometry-noise", "expected T,R", bad});
    ExpectBadInput({"suite", kPaperRoom, "--odometry-noise", bad, "--out", "out"}, dir.path(),
                   {"--odometry-noise", "expected T,R"});
  }
}

}  // namespace
