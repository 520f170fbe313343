// The four planners on the trap suite: the dynamic field reaches every solvable goal without
// entering an obstacle, reports no_path on the others; the classic potential field gets stuck.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "nav/astar_planner.h"
#include "nav/dynamic_field_planner.h"
#include "nav/harmonic_planner.h"
#include "nav/potential_field_planner.h"
#include "nav/trap_maps.h"

namespace fbn::nav {
namespace {

constexpr double kMaxMedianDrivenRatio = 1.15;
constexpr double kMaxMedianFieldLineRatio = 1.4;
constexpr size_t kMinSuiteSize = 20;
constexpr double kLengthTolerance_cells = 1e-9;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Every point conducts, consecutive points are valid 8-steps, start first, goal last.
void ExpectValidPath(const cv::Mat& rho, const std::vector<GridCell>& path, GridCell start,
                     GridCell goal, const std::string& what) {
  ASSERT_FALSE(path.empty()) << what;
  EXPECT_EQ(path.front(), start) << what;
  EXPECT_EQ(path.back(), goal) << what;
  for (size_t i = 0; i < path.size(); ++i) {
    ASSERT_TRUE(IsConducting(rho, path[i])) << what << " enters an obstacle at point " << i;
    if (i > 0) {
      ASSERT_TRUE(IsValidStep(rho, path[i - 1], path[i])) << what << " bad step at point " << i;
    }
  }
}

TEST(Planners, TrapSuite) {
  const std::vector<TrapMap> suite = MakeTrapSuite();
  ASSERT_GE(suite.size(), kMinSuiteSize);
  const DynamicFieldPlanner df;
  const PotentialFieldPlanner potential;
  const HarmonicPlanner harmonic;
  const AStarPlanner astar;
  std::vector<double> driven_ratio, line_ratio, harmonic_ratio;
  int potential_stuck_on_traps = 0, traps = 0, harmonic_ok = 0, solvable = 0;
  std::printf("%-28s %8s %8s %8s %10s %10s %10s\n", "map", "A*", "df", "df line", "potential",
              "harmonic", "df iters");
  for (const TrapMap& t : suite) {
    SCOPED_TRACE(t.name);
    ASSERT_TRUE(IsConducting(t.conductivity, t.start));
    ASSERT_TRUE(IsConducting(t.conductivity, t.goal));
    const PlanResult ref = astar.Plan(t.conductivity, t.start, t.goal);
    ASSERT_EQ(ref.status == PlanStatus::kOk, t.solvable);
    const PlanResult d = df.Plan(t.conductivity, t.start, t.goal);
    const PlanResult p = potential.Plan(t.conductivity, t.start, t.goal);
    const PlanResult h = harmonic.Plan(t.conductivity, t.start, t.goal);
    if (!t.solvable) {
      EXPECT_EQ(d.status, PlanStatus::kNoPath);
      EXPECT_EQ(h.status, PlanStatus::kNoPath);
      EXPECT_NE(p.status, PlanStatus::kOk);
      std::printf("%-28s %8s %8s %8s %10s %10s\n", t.name.c_str(), "no_path",
                  std::string(StatusName(d.status)).c_str(), "-",
                  std::string(StatusName(p.status)).c_str(),
                  std::string(StatusName(h.status)).c_str());
      continue;
    }
    ++solvable;
    ASSERT_EQ(d.status, PlanStatus::kOk);
    ExpectValidPath(t.conductivity, d.points, t.start, t.goal, "df points");
    ExpectValidPath(t.conductivity, d.field_points, t.start, t.goal, "df field line");
    ExpectValidPath(t.conductivity, ref.points, t.start, t.goal, "A*");
    EXPECT_NEAR(d.length_cells, OctileLength(d.points), kLengthTolerance_cells);
    EXPECT_GE(d.length_cells, ref.length_cells - kLengthTolerance_cells);
    driven_ratio.push_back(d.length_cells / ref.length_cells);
    line_ratio.push_back(OctileLength(d.field_points) / ref.length_cells);
    if (p.status == PlanStatus::kOk) {
      ExpectValidPath(t.conductivity, p.points, t.start, t.goal, "potential");
    }
    if (t.potential_field_trap) {
      ++traps;
      if (p.status != PlanStatus::kOk) ++potential_stuck_on_traps;
    }
    if (h.status == PlanStatus::kOk) {
      ExpectValidPath(t.conductivity, h.points, t.start, t.goal, "harmonic");
      ++harmonic_ok;
      harmonic_ratio.push_back(h.length_cells / ref.length_cells);
    }
    std::printf("%-28s %8.1f %8.3f %8.3f %10s %10s %10d\n", t.name.c_str(), ref.length_cells,
                driven_ratio.back(), line_ratio.back(), std::string(StatusName(p.status)).c_str(),
                h.status == PlanStatus::kOk
                    ? std::to_string(h.length_cells / ref.length_cells).substr(0, 5).c_str()
                    : std::string(StatusName(h.status)).c_str(),
                d.solver_iterations);
  }
  std::printf(
      "df: %zu/%d solvable reached, driven median %.3f max %.3f, line median %.3f max %.3f\n",
      driven_ratio.size(), solvable, Median(driven_ratio),
      *std::max_element(driven_ratio.begin(), driven_ratio.end()), Median(line_ratio),
      *std::max_element(line_ratio.begin(), line_ratio.end()));
  std::printf("potential field stuck on %d of %d traps; harmonic reached %d of %d (median %.3f)\n",
              potential_stuck_on_traps, traps, harmonic_ok, solvable, Median(harmonic_ratio));
  EXPECT_LE(Median(driven_ratio), kMaxMedianDrivenRatio);
  EXPECT_LE(Median(line_ratio), kMaxMedianFieldLineRatio);
  EXPECT_GE(potential_stuck_on_traps * 2, traps) << "the classic potential field should fail on "
                                                    "most traps";
}

TEST(Planners, ValidateAtTheDoor) {
  const DynamicFieldPlanner df;
  const cv::Mat rho(10, 10, CV_64FC1, cv::Scalar(1.0));
  EXPECT_THROW(df.Plan(cv::Mat(), {0, 0}, {1, 1}), std::invalid_argument);
  EXPECT_THROW(df.Plan(cv::Mat(10, 10, CV_8UC1), {0, 0}, {1, 1}), std::invalid_argument);
  EXPECT_THROW(df.Plan(rho, {-1, 0}, {1, 1}), std::invalid_argument);
  EXPECT_THROW(df.Plan(rho, {0, 0}, {10, 1}), std::invalid_argument);
  cv::Mat bad = rho.clone();
  bad.at<double>(3, 3) = 2.0;
  EXPECT_THROW(df.Plan(bad, {0, 0}, {1, 1}), std::invalid_argument);
  cv::Mat blocked = rho.clone();
  blocked.at<double>(5, 5) = 0.0;
  EXPECT_EQ(df.Plan(blocked, {5, 5}, {1, 1}).status, PlanStatus::kStartBlocked);
  EXPECT_EQ(df.Plan(blocked, {1, 1}, {5, 5}).status, PlanStatus::kGoalBlocked);
  const PlanResult same = df.Plan(rho, {4, 4}, {4, 4});
  EXPECT_EQ(same.status, PlanStatus::kOk);
  EXPECT_EQ(same.points.size(), 1u);
}

TEST(Planners, OpenFieldStraightLine) {
  const cv::Mat rho(40, 60, CV_64FC1, cv::Scalar(1.0));
  for (const Planner* p :
       std::initializer_list<const Planner*>{new DynamicFieldPlanner, new HarmonicPlanner,
                                             new AStarPlanner, new PotentialFieldPlanner}) {
    const std::unique_ptr<const Planner> owner(p);
    const PlanResult r = p->Plan(rho, {5, 30}, {50, 10});
    ASSERT_EQ(r.status, PlanStatus::kOk) << p->name();
    const double octile = 25.0 + 20.0 * std::sqrt(2.0);
    EXPECT_NEAR(r.length_cells, octile, kLengthTolerance_cells) << p->name();
  }
}

}  // namespace
}  // namespace fbn::nav
