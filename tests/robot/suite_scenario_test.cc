// `fbn suite` end to end with the real `fbn run`: a scene whose expectations cannot be met makes
// the suite exit 1 naming it, and two jobs at a time are faster than one. Labelled "scenario"
// (whole simulated runs): ctest runs them in the Release build, not under the sanitizers.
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

}  // namespace
