// `fbn run`: the FBN cycle on scenes in the simulator, judged on the simulator's ground truth.
// Labelled "scenario" (whole simulated runs): Release only, not under the sanitizers.
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "robot/eval/scene_run.h"
#include "sim/scene.h"
#include "tests/robot/run_fbn.h"

namespace fbn::robot {
namespace {

namespace fs = std::filesystem;

constexpr char kPanels[][20] = {"1_left_image",    "2_right_image", "3_flow",
                                "4_depth",         "5_obstacles",   "6_RCM",
                                "7_dynamic_field", "8_motion_path"};

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fbn_run_test_" + name);
  fs::remove_all(dir);
  return dir;
}

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// `fbn run scenes/NAME.yaml FLAGS` into a fresh folder, and the scene it ran.
struct SceneRun {
  fs::path out;
  test::FbnRun run;
  sim::Scene scene;
};

SceneRun RunScene(const std::string& name, const std::string& flags,
                  const std::string& folder = "") {
  const std::string file = FBN_SOURCE_DIR "/scenes/" + name + ".yaml";
  const fs::path out = FreshDir(folder.empty() ? name : folder);
  test::FbnRun run = test::RunFbn("run " + file + " " + flags + " --out " + out.string());
  return {out, std::move(run), sim::LoadScene(file)};
}

// The paper's experiment, as the README's main command runs it.
TEST(Run, PaperRoomReachesTheGoalWithoutCollision) {
  const SceneRun r = RunScene("paper_room", "");
  const fs::path& out = r.out;
  const test::FbnRun& run = r.run;
  const sim::Scene& scene = r.scene;
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json m = ReadJson(out / "metrics.json");
  EXPECT_TRUE(m["goal_reached"].get<bool>()) << run.output;
  EXPECT_LE(m["final_distance_to_goal_m"].get<double>(), scene.expect.goal_radius_m);
  EXPECT_EQ(m["collisions"].get<int>(), 0);
  EXPECT_LE(m["cycles"].get<int>(), scene.expect.max_cycles);
  EXPECT_TRUE(m["success"].get<bool>());
  // The driven path is no shorter than the optimum (a check on both measurements).
  EXPECT_GE(m["path_length_m"].get<double>(), m["optimal_length_m"].get<double>());

  // Every imaging cycle has the eight panels, and the report shows each cycle's sheet.
  const std::string report = ReadText(out / "report.html");
  int imaging_cycles = 0;
  for (const nlohmann::json& c : m["cycle_metrics"]) {
    // Every cycle says where it aimed: the goal, or a point of the floor memory's plan.
    ASSERT_TRUE(c["aim_W"].is_array()) << c;
    EXPECT_EQ(c["aim_W"].size(), 2u);
    ASSERT_TRUE(c["aim_is_goal"].is_boolean()) << c;
    if (c["aim_is_goal"].get<bool>()) {
      EXPECT_NEAR(c["aim_W"][0].get<double>(), scene.goal_W.x(), 1e-9);
      EXPECT_NEAR(c["aim_W"][1].get<double>(), scene.goal_W.y(), 1e-9);
    }
    if (!c.contains("panels")) continue;
    ++imaging_cycles;
    const fs::path folder = out / fs::path(c["panels"].get<std::string>()).parent_path();
    for (const char* panel : kPanels) {
      EXPECT_TRUE(fs::exists(folder / (std::string(panel) + ".png"))) << folder << " " << panel;
    }
    EXPECT_NE(report.find(c["panels"].get<std::string>()), std::string::npos);
  }
  EXPECT_GT(imaging_cycles, 0);
  for (const char* map : {"topdown.png", "enclosure.png"}) {
    EXPECT_TRUE(fs::exists(out / map)) << map;
    EXPECT_NE(report.find(std::string("src=\"") + map), std::string::npos) << map;
  }
  // A reachable goal: the enclosure test does not find it enclosed on the supported cells.
  EXPECT_FALSE(m["enclosed_on_supported_cells"].get<bool>());
}

// The 2 cm marker 1.5 m ahead: seen, then below the view when the robot is close. The first leg
// of a later cycle crosses floor only an earlier view saw, so the robot must remember the
// marker's short blob there (the last view's contacts) rather than drive into it.
TEST(Run, MarkerIsPassedWithoutTouchingIt) {
  const SceneRun r = RunScene("marker", "--no-panels");
  const test::FbnRun& run = r.run;
  const sim::Scene& scene = r.scene;
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json m = ReadJson(r.out / "metrics.json");
  EXPECT_TRUE(m["goal_reached"].get<bool>()) << run.output;
  EXPECT_EQ(m["collisions"].get<int>(), 0) << run.output;
  EXPECT_EQ(m["bumps"].get<int>(), 0) << run.output;
  EXPECT_LE(m["cycles"].get<int>(), scene.expect.max_cycles);
}

// The 0.44 m corridor is narrower than twice the radius plus clearance_margin_m (0.50 m), so
// every view closes it; the second try with tight_clearance_margin_m (0.40 m) opens it. On noise
// seed 3 the robot passes it without a touch (seeds 1-4 in docs/suite.md).
TEST(Run, CorridorIsPassedOnTheTightMargin) {
  const SceneRun r = RunScene("corridor", "--no-panels --seed 3");
  const test::FbnRun& run = r.run;
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json m = ReadJson(r.out / "metrics.json");
  EXPECT_TRUE(m["goal_reached"].get<bool>()) << run.output;
  EXPECT_LE(m["final_distance_to_goal_m"].get<double>(), r.scene.expect.goal_radius_m);
  EXPECT_EQ(m["collisions"].get<int>(), 0) << run.output;
  int tight = 0;
  for (const nlohmann::json& c : m["cycle_metrics"]) tight += c["tight_clearance"].get<bool>();
  EXPECT_GT(tight, 0) << "no cycle needed the tight margin";
}

// The goal inside a ring of eight boxes whose gaps are narrower than the robot: the run ends
// reporting no path, which the enclosure memory may judge only once the ring's faces are seen
// all round (unseen floor counts as passable), and touches nothing on the way round.
TEST(Run, EnclosedGoalEndsWithNoPath) {
  const SceneRun r = RunScene("unreachable", "--no-panels");
  const test::FbnRun& run = r.run;
  ASSERT_EQ(run.exit_code, 0) << run.output;
  ASSERT_LT(OptimalPathLength_m(r.scene, 0.02), 0.0) << "the scene's goal must be unreachable";
  const nlohmann::json m = ReadJson(r.out / "metrics.json");
  EXPECT_EQ(m["outcome"], "no_path") << run.output;
  EXPECT_TRUE(m["no_path_reported"].get<bool>()) << run.output;
  EXPECT_EQ(m["collisions"].get<int>(), 0) << run.output;
  EXPECT_LE(m["cycles"].get<int>(), r.scene.expect.max_cycles);
  EXPECT_FALSE(m["goal_reached"].get<bool>());
  // The verdict rests on real obstacles: with every enclosure memory cell farther than 8 cm from
  // the ground truth's obstacles forgotten, the goal is still enclosed.
  EXPECT_TRUE(m["enclosed_on_supported_cells"].get<bool>()) << run.output;
  EXPECT_GT(m["enclosure_obstacle_cells"].get<int>(), 0);
  EXPECT_LT(m["enclosure_unsupported_cells"].get<int>(), m["enclosure_obstacle_cells"].get<int>());
  EXPECT_TRUE(fs::exists(r.out / "enclosure.png"));
}

/// The run's median obstacle precision over its imaging cycles.
double MedianPrecision(const nlohmann::json& m) { return m["obstacle_precision"].get<double>(); }

// The paper's room planned on the map checked against the images (the default,
// nav/floor_layer_check.h) and on the basic map (--obstacle-map basic, with the margins it was
// tuned with): both reach the goal without a touch, metrics.json says which map each planned on,
// and the checked map's median precision is the higher (0.97 against 0.88 on the suite,
// docs/suite.md) and at least the obstacle stage's bound.
TEST(Run, ObstacleMapOptionChoosesTheMapPlannedOn) {
  const SceneRun checked = RunScene("paper_room", "--no-panels", "paper_room_checked");
  const SceneRun basic =
      RunScene("paper_room", "--no-panels --obstacle-map basic", "paper_room_basic");
  ASSERT_EQ(basic.run.exit_code, 0) << basic.run.output;
  ASSERT_EQ(checked.run.exit_code, 0) << checked.run.output;
  const nlohmann::json b = ReadJson(basic.out / "metrics.json");
  const nlohmann::json c = ReadJson(checked.out / "metrics.json");
  EXPECT_EQ(b["obstacle_map"], "basic");
  EXPECT_EQ(c["obstacle_map"], "checked");
  EXPECT_TRUE(b["success"].get<bool>()) << basic.run.output;
  EXPECT_TRUE(c["success"].get<bool>()) << checked.run.output;
  constexpr double kObstacleStagePrecisionBound = 0.95;  // the obstacle tests' bound
  EXPECT_GE(MedianPrecision(c), kObstacleStagePrecisionBound);
  EXPECT_GT(MedianPrecision(c), MedianPrecision(b) + 0.03)
      << "checked " << MedianPrecision(c) << ", basic " << MedianPrecision(b);
}

TEST(Run, OptimalLengthOfAnEmptyRoomIsTheStraightLine) {
  const sim::Scene scene = sim::LoadScene(FBN_SOURCE_DIR "/scenes/empty_room.yaml");
  const double straight_m =
      (scene.goal_W - Eigen::Vector2d(scene.robot.start.x_m, scene.robot.start.y_m)).norm();
  // On a 2 cm grid the start and goal snap to cell centres: within one cell of the line.
  constexpr double kResolution_m = 0.02;
  EXPECT_NEAR(OptimalPathLength_m(scene, kResolution_m), straight_m, kResolution_m);
  const sim::Scene enclosed = sim::LoadScene(FBN_SOURCE_DIR "/scenes/unreachable.yaml");
  EXPECT_LT(OptimalPathLength_m(enclosed, kResolution_m), 0.0);
}

TEST(Run, BadInputExitsTwoAndWritesNothing) {
  const fs::path out = FreshDir("bad");
  test::FbnRun r = test::RunFbn("run /nonexistent/scene.yaml --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/scene.yaml"), std::string::npos) << r.output;
  r = test::RunFbn("run " FBN_SOURCE_DIR "/scenes/paper_room.yaml --planner dijkstra --out " +
                   out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--planner"), std::string::npos) << r.output;
  r = test::RunFbn("run " FBN_SOURCE_DIR "/scenes/paper_room.yaml --obstacle-map exact --out " +
                   out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--obstacle-map: expected checked or basic, found \"exact\""),
            std::string::npos)
      << r.output;
  r = test::RunFbn("run " FBN_SOURCE_DIR "/tests/data/bad_scenes/" +
                   std::string("missing_room.yaml") + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(out));
  // An output path that is a file, or whose folder does not exist, is bad input too.
  const fs::path folder = FreshDir("bad_out");
  fs::create_directories(folder);
  const fs::path file = folder / "a_file";
  std::ofstream(file) << "x";
  for (const fs::path& bad : {file, file / "below"}) {
    r = test::RunFbn("run " FBN_SOURCE_DIR "/scenes/paper_room.yaml --out " + bad.string());
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.output;
    EXPECT_NE(r.output.find("output folder " + bad.string()), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace fbn::robot
