// `fbn suite` end to end with the real `fbn run`: a scene whose expectations cannot be met makes
// the suite exit 1 naming it, two jobs at a time are faster than one, and --seed runs each scene
// once per seed. Labelled "scenario" (whole simulated runs): ctest runs them in the Release
// build, not under the sanitizers.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/robot/run_fbn.h"

namespace {

namespace fs = std::filesystem;

constexpr int kExitUnmet = 1;
// Bounds each run, so that a hanging run fails instead of blocking the test.
const std::string kRunTimeout = " --timeout 120";
const fs::path kSourceDir = FBN_SOURCE_DIR;
const fs::path kScenesDir = kSourceDir / "scenes";
const fs::path kFailingScene = kSourceDir / "tests/data/suite/impossible_expectation.yaml";

fs::path FreshTempDir() {
  const fs::path dir = fs::temp_directory_path() /
                       ("fbn_suite_scenario_" + std::to_string(getpid())) /
                       ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

using fbn::test::CountOccurrences;

nlohmann::json ReadJson(const fs::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

TEST(SuiteCli, FailingExpectationExitsOneNamingSceneAndExpectation) {
  const fs::path dir = FreshTempDir();
  const fbn::test::FbnRun r =
      fbn::test::RunFbn("suite " + kFailingScene.string() + kRunTimeout + " --jobs 1 --junit " +
                        (dir / "junit.xml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, kExitUnmet) << r.output;
  EXPECT_NE(r.output.find("FAIL impossible_expectation"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no path: expected"), std::string::npos) << r.output;
  std::ifstream junit(dir / "junit.xml");
  const std::string xml((std::istreambuf_iterator<char>(junit)), std::istreambuf_iterator<char>());
  EXPECT_EQ(CountOccurrences(xml, "<failure "), 1u) << xml;
  EXPECT_TRUE(fs::exists(dir / "out/impossible_expectation/df/metrics.json"));
  EXPECT_TRUE(fs::exists(dir / "out/summary.md"));
}

TEST(SuiteCli, JobsTwoIsFasterThanJobsOne) {
  const fs::path dir = FreshTempDir();
  const std::string args = "suite " + (kScenesDir / "empty_room.yaml").string() + " " +
                           kFailingScene.string() + " --planner df,astar" + kRunTimeout;
  const auto timed = [&](int jobs, fbn::test::FbnRun& r) {
    const auto t0 = std::chrono::steady_clock::now();
    r = fbn::test::RunFbn(args + " --jobs " + std::to_string(jobs) + " --out " +
                          (dir / ("jobs" + std::to_string(jobs))).string());
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  fbn::test::FbnRun one, two;
  const double one_s = timed(1, one);
  const double two_s = timed(2, two);
  // The failing scene fails under both planners: the suite exits 1, and runs every job.
  EXPECT_EQ(one.exit_code, kExitUnmet) << one.output;
  EXPECT_EQ(two.exit_code, kExitUnmet) << two.output;
  EXPECT_EQ(ReadJson(dir / "jobs2/suite.json")["runs"].size(), 4u);
  EXPECT_LT(two_s, one_s) << "jobs 1: " << one_s << " s, jobs 2: " << two_s << " s";
  EXPECT_TRUE(fs::exists(dir / "jobs2/comparison.md"));
}

// The metrics of a run without the fields that time the machine rather than the run.
nlohmann::json WithoutTimes(nlohmann::json metrics) {
  metrics.erase("wall_time_s");
  metrics.erase("stage_time_ms");
  for (nlohmann::json& cycle : metrics["cycle_metrics"]) cycle.erase("stage_ms");
  return metrics;
}

// --seed S runs the scene as `fbn run --seed S`: the paper's scene has noise.seed 1, so seed 1
// gives the run without --seed, byte for byte but its times, and seed 2 other noise.
TEST(SuiteCli, SeedsRunEachSceneOncePerSeed) {
  const fs::path dir = FreshTempDir();
  const std::string scene = (kScenesDir / "paper_room.yaml").string();
  const fbn::test::FbnRun plain =
      fbn::test::RunFbn("suite " + scene + kRunTimeout + " --out " + (dir / "plain").string());
  const fbn::test::FbnRun seeded = fbn::test::RunFbn(
      "suite " + scene + kRunTimeout + " --seed 1,2 --jobs 2 --out " + (dir / "seeded").string());
  ASSERT_TRUE(fs::exists(dir / "plain/paper_room/df/metrics.json")) << plain.output;
  ASSERT_TRUE(fs::exists(dir / "seeded/paper_room/df/seed_1/metrics.json")) << seeded.output;
  ASSERT_TRUE(fs::exists(dir / "seeded/paper_room/df/seed_2/metrics.json")) << seeded.output;
  const nlohmann::json one =
      WithoutTimes(ReadJson(dir / "seeded/paper_room/df/seed_1/metrics.json"));
  const nlohmann::json two =
      WithoutTimes(ReadJson(dir / "seeded/paper_room/df/seed_2/metrics.json"));
  EXPECT_EQ(one, WithoutTimes(ReadJson(dir / "plain/paper_room/df/metrics.json")));
  EXPECT_NE(two["cycle_metrics"][0]["flow_epe_median_px"],
            one["cycle_metrics"][0]["flow_epe_median_px"]);
  const nlohmann::json suite = ReadJson(dir / "seeded/suite.json");
  EXPECT_EQ(suite["seeds"], nlohmann::json::array({1, 2}));
  ASSERT_EQ(suite["runs"].size(), 2u);
  EXPECT_EQ(suite["runs"][1]["seed"], 2);
  EXPECT_TRUE(fs::exists(dir / "seeded/seeds.md"));
  EXPECT_NE(seeded.output.find("| paper_room | "), std::string::npos) << seeded.output;
}

}  // namespace
