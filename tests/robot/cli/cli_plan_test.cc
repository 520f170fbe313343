// fbn plan as a user runs it: outputs on good input, exit 2 and nothing written on bad input.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include "tests/robot/run_fbn.h"

namespace {

namespace fs = std::filesystem;

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
constexpr double kLengthTolerance_cells = 1e-9;

using Result = fbn::test::FbnRun;
using fbn::test::RunFbn;

class CliPlan : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("fbn_cli_plan_test_" + std::to_string(getpid())) /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // A 12x8 .map with a wall at x = 5 open at the bottom row.
    std::ofstream map(dir_ / "wall.map");
    map << "type octile\nheight 8\nwidth 12\nmap\n";
    for (int y = 0; y < 8; ++y) {
      for (int x = 0; x < 12; ++x) map << (x == 5 && y < 7 ? '@' : '.');
      map << "\n";
    }
    cv::Mat png(40, 60, CV_8UC1, cv::Scalar(255));
    png.colRange(30, 32).rowRange(0, 30).setTo(0);
    cv::imwrite((dir_ / "room.png").string(), png);
  }
  void TearDown() override { fs::remove_all(dir_.parent_path()); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  nlohmann::json ReadJson(const std::string& out) const {
    std::ifstream f(dir_ / out / "path.json");
    return nlohmann::json::parse(f);
  }
  fs::path dir_;
};

TEST_F(CliPlan, EveryPlannerWritesPathAndPictures) {
  for (const char* planner : {"df", "potential", "harmonic", "astar"}) {
    const std::string out = std::string("out_") + planner;
    const Result r = RunFbn("plan " + Path("wall.map") + " --start 1,1 --goal 10,1 --planner " +
                            planner + " --out " + Path(out));
    ASSERT_EQ(r.exit_code, kExitOk) << planner << "\n" << r.output;
    const nlohmann::json j = ReadJson(out);
    EXPECT_EQ(j["planner"], planner);
    EXPECT_TRUE(fs::exists(dir_ / out / "field.png"));
    EXPECT_TRUE(fs::exists(dir_ / out / "path.png"));
    if (std::string(planner) == "potential") continue;  // stuck behind the wall: a result
    ASSERT_EQ(j["status"], "ok") << planner;
    const auto& points = j["points"];
    ASSERT_GE(points.size(), 2u);
    EXPECT_EQ(points.front(), nlohmann::json({1, 1}));
    EXPECT_EQ(points.back(), nlohmann::json({10, 1}));
    double length = 0.0;
    for (size_t i = 1; i < points.size(); ++i) {
      const int dx = std::abs(points[i][0].get<int>() - points[i - 1][0].get<int>());
      const int dy = std::abs(points[i][1].get<int>() - points[i - 1][1].get<int>());
      ASSERT_LE(std::max(dx, dy), 1) << "points must be 8-adjacent";
      EXPECT_NE(points[i][0].get<int>() == 5 && points[i][1].get<int>() < 7, true)
          << "point inside the wall";
      length += (dx && dy) ? std::sqrt(2.0) : 1.0;
    }
    EXPECT_NEAR(j["length"].get<double>(), length, kLengthTolerance_cells);
    EXPECT_GE(j["time_ms"].get<double>(), 0.0);
  }
}

TEST_F(CliPlan, PngMapAndTypedOutcomes) {
  Result r = RunFbn("plan " + Path("room.png") + " --start 5,5 --goal 50,5 --out " + Path("png"));
  ASSERT_EQ(r.exit_code, kExitOk) << r.output;
  EXPECT_EQ(ReadJson("png")["status"], "ok");
  r = RunFbn("plan " + Path("room.png") + " --start 5,5 --goal 30,5 --out " + Path("blocked"));
  ASSERT_EQ(r.exit_code, kExitOk) << r.output;
  EXPECT_EQ(ReadJson("blocked")["status"], "goal_blocked");
  r = RunFbn("plan " + Path("room.png") + " --start 31,5 --goal 5,5 --out " + Path("sblocked"));
  ASSERT_EQ(r.exit_code, kExitOk) << r.output;
  EXPECT_EQ(ReadJson("sblocked")["status"], "start_blocked");
}

TEST_F(CliPlan, BadInputExitsTwoAndWritesNothing) {
  std::ofstream(dir_ / "bad.map") << "type octile\nheight 3\nwidth 4\nmap\n....\n..\n";
  std::ofstream(dir_ / "empty.png") << "";
  std::ofstream(dir_ / "twice.map") << "type octile\nwidth 4\nheight 3\nwidth 4\nmap\n";
  std::ofstream(dir_ / "picture.gif") << "GIF89a";
  fs::create_directory(dir_ / "folder.png");
  const std::string wall = Path("wall.map");
  const std::pair<std::string, std::string> cases[] = {
      {wall + " --start 12,1 --goal 1,1", "outside"},
      {wall + " --start 1,1 --goal 1,8", "outside"},
      {wall + " --start -1,1 --goal 1,1", "outside"},
      {wall + " --start 1x1 --goal 1,1", "X,Y"},
      {wall + " --start 1,1 --goal 2,2 --planner rrt", "--planner"},
      {Path("bad.map") + " --start 0,0 --goal 1,1", "bad.map"},
      {Path("empty.png") + " --start 0,0 --goal 1,1", "empty.png"},
      {Path("missing.map") + " --start 0,0 --goal 1,1", "no such file"},
      {Path("twice.map") + " --start 0,0 --goal 1,1", "line 4: \"width\" given twice"},
      {Path("picture.gif") + " --start 0,0 --goal 1,1", "GIF image, not an accepted format"},
      {Path("folder.png") + " --start 0,0 --goal 1,1", "folder.png: is a folder"},
  };
  for (const auto& [args, expected] : cases) {
    const fs::path out = dir_ / "bad_out";
    const Result r = RunFbn("plan " + args + " --out " + out.string());
    EXPECT_EQ(r.exit_code, kExitBadInput) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
}

}  // namespace
