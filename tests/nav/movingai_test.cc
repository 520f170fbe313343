// The dynamic field on the Moving AI benchmark problems against their optimal lengths; the .map
// reader's messages and limits.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "nav/astar_planner.h"
#include "nav/dynamic_field_planner.h"
#include "nav/grid_map_io.h"

namespace fbn::nav {
namespace {

namespace fs = std::filesystem;

constexpr size_t kProblemsPerMap = 60;
constexpr double kMaxMedianDrivenRatio = 1.15;
constexpr double kOptimumTolerance_cells = 1e-3;  // .scen lengths are printed to 8 digits

std::string ReadText(const fs::path& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

class MovingAi : public ::testing::TestWithParam<std::pair<const char*, const char*>> {};

TEST_P(MovingAi, DynamicFieldNearOptimum) {
  const fs::path dir = fs::path(FBN_SHARED_DATA_DIR) / "movingai";
  const fs::path map = dir / GetParam().first, scen = dir / GetParam().second;
  if (!fs::exists(map) || !fs::exists(scen)) {
    GTEST_SKIP() << "Moving AI data absent: " << map << " / " << scen;
  }
  const GridMapLoad load = LoadGridMap(map.string());
  ASSERT_TRUE(load.conductivity) << load.error;
  std::string error;
  const auto problems = ParseScenario(ReadText(scen), &error);
  ASSERT_TRUE(problems) << error;
  ASSERT_GE(problems->size(), kProblemsPerMap);
  const DynamicFieldPlanner df;
  const AStarPlanner astar;
  std::vector<double> driven, line;
  int solved = 0;
  // Every k-th problem, so all length buckets are covered.
  const size_t stride = problems->size() / kProblemsPerMap;
  for (size_t k = 0; k < kProblemsPerMap; ++k) {
    const ScenarioProblem& p = (*problems)[k * stride];
    SCOPED_TRACE(k * stride);
    const PlanResult ref = astar.Plan(*load.conductivity, p.start, p.goal);
    ASSERT_EQ(ref.status, PlanStatus::kOk);
    EXPECT_NEAR(ref.length_cells, p.optimal_length_cells, kOptimumTolerance_cells);
    const PlanResult r = df.Plan(*load.conductivity, p.start, p.goal);
    ASSERT_EQ(r.status, PlanStatus::kOk);
    for (size_t i = 0; i < r.points.size(); ++i) {
      ASSERT_TRUE(IsConducting(*load.conductivity, r.points[i]));
      if (i > 0) {
        ASSERT_TRUE(IsValidStep(*load.conductivity, r.points[i - 1], r.points[i]));
      }
    }
    ASSERT_EQ(r.points.back(), p.goal);
    ++solved;
    if (p.optimal_length_cells > 0.0) {
      driven.push_back(r.length_cells / p.optimal_length_cells);
      line.push_back(OctileLength(r.field_points) / p.optimal_length_cells);
    }
  }
  std::printf(
      "%s: %d/%zu solved; driven/optimum median %.3f p90 %.3f max %.3f; field line "
      "median %.3f max %.3f\n",
      GetParam().first, solved, kProblemsPerMap, Median(driven),
      [&] {
        std::vector<double> s = driven;
        std::sort(s.begin(), s.end());
        return s[s.size() * 9 / 10];
      }(),
      *std::max_element(driven.begin(), driven.end()), Median(line),
      *std::max_element(line.begin(), line.end()));
  EXPECT_LE(Median(driven), kMaxMedianDrivenRatio);
}

INSTANTIATE_TEST_SUITE_P(Maps, MovingAi,
                         ::testing::Values(std::pair{"arena.map", "arena.map.scen"},
                                           std::pair{"random-32-32-10.map",
                                                     "random-32-32-10-random-1.scen"}));

TEST(GridMapIo, ParsesMovingAiMap) {
  const GridMapLoad ok = ParseMovingAiMap("type octile\nheight 2\nwidth 3\nmap\n.@G\nTSW\n");
  ASSERT_TRUE(ok.conductivity) << ok.error;
  EXPECT_EQ(ok.conductivity->rows, 2);
  EXPECT_EQ(ok.conductivity->cols, 3);
  EXPECT_EQ(ok.conductivity->at<double>(0, 0), 1.0);
  EXPECT_EQ(ok.conductivity->at<double>(0, 1), 0.0);
  EXPECT_EQ(ok.conductivity->at<double>(0, 2), 1.0);
  EXPECT_EQ(ok.conductivity->at<double>(1, 0), 0.0);
  EXPECT_EQ(ok.conductivity->at<double>(1, 1), 1.0);
  EXPECT_EQ(ok.conductivity->at<double>(1, 2), 0.0);
}

TEST(GridMapIo, ChecksTheDeclaredSizeBeforeAllocating) {
  // 16384 x 16384 = 2^28 cells (2 GiB as CV_64F) in a 40-byte header: refused from the header.
  const GridMapLoad huge = ParseMovingAiMap("type octile\nheight 16384\nwidth 16384\nmap\n");
  EXPECT_FALSE(huge.conductivity);
  EXPECT_NE(huge.error.find("line 3: 16384x16384 = 268435456 cells, over the limit of 4194304"),
            std::string::npos)
      << huge.error;
  // The limit is inclusive: a 16384 x 256 map (2^22 cells) is read.
  std::string text = "type octile\nheight 256\nwidth 16384\nmap\n";
  for (int y = 0; y < 256; ++y) text += std::string(16384, '.') + "\n";
  const GridMapLoad at_limit = ParseMovingAiMap(text);
  ASSERT_TRUE(at_limit.conductivity) << at_limit.error;
  EXPECT_EQ(static_cast<std::int64_t>(at_limit.conductivity->total()), kMaxGridCells);
}

TEST(GridMapIo, LoadRefusesWhatIsNotAFile) {
  const fs::path dir =
      fs::temp_directory_path() / ("fbn_movingai_test_" + std::to_string(getpid()));
  fs::create_directories(dir / "folder.map");
  const fs::path fifo = dir / "fifo.png";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const std::pair<std::string, std::string> cases[] = {
      {(dir / "folder.map").string(), "is a folder, not a file"},
      {fifo.string(), "is a FIFO (named pipe), not a regular file"},
      {"/dev/zero", "is a character device, not a regular file"},
      {(dir / "missing.map").string(), "no such file"},
  };
  for (const auto& [path, expected] : cases) {
    const GridMapLoad load = LoadGridMap(path);
    EXPECT_FALSE(load.conductivity) << path;
    EXPECT_EQ(load.error, path + ": " + expected);
  }
  fs::remove_all(dir);
}

TEST(GridMapIo, RejectsMalformedMaps) {
  for (const char* bad :
       {"", "type octile\nheight 2\nwidth 3\nmap\n...\n",
        "type octile\nheight 2\nwidth 3\nmap\n...\n..\n", "type octile\nheight -1\nwidth 3\nmap\n",
        "type octile\nwidth x\n", "type octile\nheight 1\nwidth 1\nnomap\n."}) {
    const GridMapLoad load = ParseMovingAiMap(bad);
    EXPECT_FALSE(load.conductivity) << bad;
    EXPECT_FALSE(load.error.empty()) << bad;
  }
  // Each problem has its own message, naming the line.
  const std::pair<const char*, const char*> named[] = {
      {"type octile\nheight 2\nheight 3\nwidth 3\nmap\n",
       "line 3: \"height\" given twice (first on line 2)"},
      {"type octile\nwidth 2\nheight 3\nwidth 3\nmap\n",
       "line 4: \"width\" given twice (first on line 2)"},
      {"type octile\nheight 0\nwidth 3\nmap\n", "line 2: height 0 must be in 1..16384"},
      {"type octile\nheight 2\nwidth 99999999999\nmap\n",
       "line 3: width 99999999999 must be in 1..16384"},
      {"type octile\nheight 2\nwidth 3 4\nmap\n", "line 3: expected \"width\" and a whole number"},
      {"type octile\nheight 2\ndepth 3\nmap\n",
       "line 3: expected \"height H\", \"width W\" or \"map\", found \"depth 3\""},
      {"type octile\nheight 2\nwidth 3\nmap\n...\n", "line 6: expected 2 map rows, found 1"},
      {"type octile\nheight 2\nwidth 3\nmap\n...\n..\n", "line 6: map row 1 has 2 characters"},
      {"", "line 1: expected \"type octile\""},
  };
  for (const auto& [text, expected] : named) {
    const GridMapLoad load = ParseMovingAiMap(text);
    EXPECT_FALSE(load.conductivity) << text;
    EXPECT_NE(load.error.find(expected), std::string::npos) << text << "\n" << load.error;
  }
  std::string error;
  EXPECT_FALSE(ParseScenario("nonsense\n", &error));
  EXPECT_FALSE(ParseScenario("version 1\n0\tm.map\t3\n", &error));
  EXPECT_NE(error.find("line 2"), std::string::npos);
}

}  // namespace
}  // namespace fbn::nav
