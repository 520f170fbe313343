// The dynamic field on the Moving AI benchmark problems against their optimal lengths.
#include <algorithm>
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

TEST(GridMapIo, RejectsMalformedMaps) {
  for (const char* bad :
       {"", "type octile\nheight 2\nwidth 3\nmap\n...\n",
        "type octile\nheight 2\nwidth 3\nmap\n...\n..\n", "type octile\nheight -1\nwidth 3\nmap\n",
        "type octile\nwidth x\n", "type octile\nheight 1\nwidth 1\nnomap\n."}) {
    const GridMapLoad load = ParseMovingAiMap(bad);
    EXPECT_FALSE(load.conductivity) << bad;
    EXPECT_FALSE(load.error.empty()) << bad;
  }
  std::string error;
  EXPECT_FALSE(ParseScenario("nonsense\n", &error));
  EXPECT_FALSE(ParseScenario("version 1\n0\tm.map\t3\n", &error));
  EXPECT_NE(error.find("line 2"), std::string::npos);
}

}  // namespace
}  // namespace fbn::nav
