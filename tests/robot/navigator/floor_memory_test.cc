// The floor memory (robot/navigator/floor_memory.h): evidence per cell, the planning window's
// clearance against closed-form distances, and enclosure.
#include "robot/navigator/floor_memory.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace fbn::robot {
namespace {

constexpr double kCell_m = 0.04;
/// Unknown cells' conductivity in the windows below.
constexpr double kUnknown = 0.6;

FloorMemory Memory() { return FloorMemory(FloorMemoryOptions{.cell_m = kCell_m, .extent_m = 8.0}); }

/// Points every 0.01 rad on a circle round `centre`, leaving out an arc of gap_rad centred on +x.
std::vector<Eigen::Vector2d> RingPoints(const Eigen::Vector2d& centre, double radius_m,
                                        double gap_rad) {
  std::vector<Eigen::Vector2d> points;
  for (double a = gap_rad / 2; a < 2.0 * M_PI - gap_rad / 2; a += 0.01) {
    points.emplace_back(centre + radius_m * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  return points;
}

TEST(FloorMemory, CellCentresRoundTrip) {
  const FloorMemory m = Memory();
  const Eigen::Vector2d p(1.234, -0.567);
  const std::optional<FloorCell> c = m.CellOf(p);
  ASSERT_TRUE(c);
  // The centre is within half a cell of the point on each axis.
  EXPECT_LE(std::abs(m.CentreOf(*c).x() - p.x()), 0.5 * kCell_m);
  EXPECT_LE(std::abs(m.CentreOf(*c).y() - p.y()), 0.5 * kCell_m);
  EXPECT_FALSE(m.CellOf({4.01, 0.0}));  // outside the 8 m square centred on W's origin
  EXPECT_FALSE(m.CellOf({0.0, -4.01}));
}

TEST(FloorMemory, EvidenceAccumulatesAndOneCycleCountsOnce) {
  // Obstacle views +2, free views −1, an obstacle from +3 on.
  FloorMemory m(FloorMemoryOptions{
      .cell_m = kCell_m, .extent_m = 8.0, .obstacle_gain = 2, .free_gain = 1, .obstacle_score = 3});
  const Eigen::Vector2d p(0.5, 0.5);
  EXPECT_TRUE(m.Empty());
  EXPECT_EQ(m.State(p), FloorCellState::kUnknown);
  // Many free points in one cell in one cycle count once: −1.
  m.Observe({p, p, p + Eigen::Vector2d(0.001, 0.001)}, {});
  EXPECT_FALSE(m.Empty());
  EXPECT_EQ(m.State(p), FloorCellState::kFree);
  // Obstacle views: +1 (seen once: not yet an obstacle), then +3 (a cycle that saw both counts
  // as an obstacle view).
  m.Observe({}, {p, p});
  EXPECT_EQ(m.State(p), FloorCellState::kUnknown);
  m.Observe({p}, {p});
  EXPECT_EQ(m.State(p), FloorCellState::kObstacle);
  // One free view takes it back below obstacle_score: +2.
  m.Observe({p}, {});
  EXPECT_EQ(m.State(p), FloorCellState::kUnknown);
  // A neighbouring cell is untouched.
  EXPECT_EQ(m.State(p + Eigen::Vector2d(kCell_m, 0.0)), FloorCellState::kUnknown);
}

TEST(FloorMemory, SweptDiscIsFreeAndBumpsAreObstacles) {
  FloorMemory m = Memory();
  const Eigen::Vector2d a(0.0, 0.0), b(1.0, 0.0);
  constexpr double kRadius_m = 0.15;
  for (int i = 0; i < 4; ++i) m.Observe({}, {Eigen::Vector2d(0.5, 0.1)});
  EXPECT_EQ(m.State({0.5, 0.1}), FloorCellState::kObstacle);
  m.MarkSwept(a, b, kRadius_m);
  EXPECT_EQ(m.State({0.5, 0.1}), FloorCellState::kFree);  // swept: nothing stands there
  EXPECT_EQ(m.State({0.5, 0.1 + kRadius_m + kCell_m}), FloorCellState::kUnknown);
  EXPECT_EQ(m.State({-kRadius_m - kCell_m, 0.0}), FloorCellState::kUnknown);
  m.MarkBump({0.5, 0.1});
  EXPECT_EQ(m.State({0.5, 0.1}), FloorCellState::kObstacle);
  // A bump holds against max_score − obstacle_score free views.
  const FloorMemoryOptions o;
  for (int i = 0; i < o.max_score - o.obstacle_score; ++i) m.Observe({{0.5, 0.1}}, {});
  EXPECT_EQ(m.State({0.5, 0.1}), FloorCellState::kObstacle);
}

TEST(FloorMemory, WindowBlocksCellsWithinTheClearanceOfAnObstacle) {
  FloorMemory m = Memory();
  const Eigen::Vector2d obstacle(1.0, 1.0);
  m.Observe({{0.0, 0.0}}, {obstacle});
  m.Observe({{0.0, 0.0}}, {obstacle});
  constexpr double kClearance_m = 0.2;
  const FloorWindow w = m.ConductivityWindow({0.0, 0.0}, {2.0, 0.0}, 0.5, kClearance_m, kUnknown);
  const Eigen::Vector2d centre = m.CentreOf(*m.CellOf(obstacle));
  int blocked = 0;
  for (int y = 0; y < w.conductivity.rows; ++y) {
    for (int x = 0; x < w.conductivity.cols; ++x) {
      const double d = (w.CentreOf({x, y}) - centre).norm();
      const double v = w.conductivity.at<double>(y, x);
      // Closed form: blocked exactly within the clearance of the obstacle cell's centre
      // (a micrometre of slack for the centres' rounding).
      if (d <= kClearance_m - 1e-6) {
        EXPECT_EQ(v, 0.0) << x << "," << y;
      }
      if (d > kClearance_m + 1e-6) {
        EXPECT_GT(v, 0.0) << x << "," << y;
      }
      blocked += v == 0.0;
    }
  }
  EXPECT_GT(blocked, 0);
  // The window holds both points and the margin: the free cell conducts 1, unknown kUnknown.
  EXPECT_EQ(w.conductivity.at<double>(w.CellOf({0.0, 0.0}).y, w.CellOf({0.0, 0.0}).x), 1.0);
  const nav::GridCell far = w.CellOf({2.0, -0.4});
  ASSERT_TRUE(w.Contains(far));
  EXPECT_EQ(w.conductivity.at<double>(far.y, far.x), kUnknown);
  EXPECT_THROW(m.ConductivityWindow({0, 0}, {1, 0}, 0.5, 0.2, 0.4), std::invalid_argument);
}

// A ring of obstacle points around the goal, gaps narrower than twice the clearance: the goal is
// enclosed; with one gap wider, it is not.
TEST(FloorMemory, RingEnclosesTheGoal) {
  constexpr double kRingRadius_m = 0.6, kClearance_m = 0.23;
  const Eigen::Vector2d goal(2.0, 0.0), start(-1.0, 0.0);
  auto ring = [&](double gap_rad) {
    FloorMemory m = Memory();
    const std::vector<Eigen::Vector2d> points = RingPoints(goal, kRingRadius_m, gap_rad);
    m.Observe({}, points);
    m.Observe({}, points);
    const FloorWindow w = m.ConductivityWindow(start, goal, 1.0, kClearance_m, kUnknown);
    return Connected(w.conductivity, w.CellOf(start), w.CellOf(goal));
  };
  EXPECT_FALSE(ring(0.0));
  // A gap of 0.2 m arc (< 2 × 0.23 m) stays closed; one of 1.2 m opens.
  EXPECT_FALSE(ring(0.2 / kRingRadius_m));
  EXPECT_TRUE(ring(1.2 / kRingRadius_m));
}

// JudgeEnclosure on the same ring: enclosed, a way once a sector of its cells is forgotten
// (KeepingObstacles), and no judgement with the goal inside an obstacle's clearance.
TEST(FloorMemory, JudgeEnclosureAndKeepingObstacles) {
  constexpr double kRingRadius_m = 0.6, kClearance_m = 0.13, kGoalRadius_m = 0.05;
  const Eigen::Vector2d goal(2.0, 0.0), start(-1.0, 0.0);
  FloorMemory m = Memory();
  const std::vector<Eigen::Vector2d> points = RingPoints(goal, kRingRadius_m, 0.0);
  m.Observe({}, points);
  m.Observe({}, points);
  auto judge = [&](const FloorMemory& memory, const Eigen::Vector2d& to) {
    return JudgeEnclosure(memory, start, to, kClearance_m, 1.0, kUnknown, kGoalRadius_m);
  };
  EXPECT_EQ(judge(m, goal), MemoryVerdict::kEnclosed);
  // Forget the cells of the ring's western sector (within 0.3 m of its west point): a way opens.
  const Eigen::Vector2d west = goal - Eigen::Vector2d(kRingRadius_m, 0.0);
  int kept = 0, forgotten = 0;
  const FloorMemory opened = m.KeepingObstacles([&](const Eigen::Vector2d& p) {
    const bool keep = (p - west).norm() > 0.3;
    (keep ? kept : forgotten) += 1;
    return keep;
  });
  EXPECT_GT(kept, 0);
  EXPECT_GT(forgotten, 0);
  EXPECT_EQ(judge(opened, goal), MemoryVerdict::kWay);
  EXPECT_EQ(opened.State(west), FloorCellState::kUnknown);
  // The copy is deep: the original still holds the sector and still encloses the goal.
  EXPECT_EQ(m.State(west), FloorCellState::kObstacle);
  EXPECT_EQ(judge(m, goal), MemoryVerdict::kEnclosed);
  // A goal on the ring itself lies within the clearance of its cells: no judgement.
  EXPECT_EQ(judge(m, goal + Eigen::Vector2d(0.0, kRingRadius_m)), MemoryVerdict::kNoJudgement);
}

TEST(FloorMemory, NearestConductingCell) {
  cv::Mat grid(5, 5, CV_64FC1, cv::Scalar(0.0));
  grid.at<double>(1, 4) = 1.0;
  grid.at<double>(4, 4) = 1.0;
  const std::optional<nav::GridCell> c = NearestConducting(grid, {2, 2}, 3);
  ASSERT_TRUE(c);
  EXPECT_EQ(*c, (nav::GridCell{4, 1}));  // √5 away, nearer than (4, 4) at √8
  EXPECT_FALSE(NearestConducting(grid, {0, 0}, 2));
}

TEST(FloorMemory, OptionsAreChecked) {
  EXPECT_THROW(FloorMemory(FloorMemoryOptions{.cell_m = 0.0}), std::invalid_argument);
  EXPECT_THROW(FloorMemory(FloorMemoryOptions{.obstacle_gain = 0}), std::invalid_argument);
  const FloorMemoryOptions too_fine{.cell_m = 0.001, .extent_m = 100.0};
  EXPECT_NE(too_fine.Problems(), "");
  EXPECT_EQ(FloorMemoryOptions().Problems(), "");
}

}  // namespace
}  // namespace fbn::robot
