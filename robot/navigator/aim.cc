// Choose an aim: the goal, or a point of the floor memory's plan once the run stalls; and the
// enclosure test on the memory.
#include <cmath>

#include "robot/navigator/navigator_impl.h"

namespace fbn::robot {
namespace {

// Whether every cell of the straight line a → b (sampled at a quarter cell) conducts.
bool LineOfSight(const cv::Mat& grid, nav::GridCell a, nav::GridCell b) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const int steps = static_cast<int>(std::ceil(4.0 * std::max(std::abs(dx), std::abs(dy))));
  for (int i = 0; i <= steps; ++i) {
    const double t = steps > 0 ? double(i) / steps : 0.0;
    const nav::GridCell c{static_cast<int>(std::lround(a.x + t * dx)),
                          static_cast<int>(std::lround(a.y + t * dy))};
    if (!nav::IsConducting(grid, c)) return false;
  }
  return true;
}

}  // namespace

MemoryVerdict Navigator::Impl::ChooseAim(const Eigen::Vector2d& goal_W, CycleRecord& record) {
  const double goal_distance_m = WorldToBase(record.pose_start_W, goal_W).norm();
  if (goal_distance_m < best_goal_distance_m - options.memory_progress_m) {
    best_goal_distance_m = goal_distance_m;
    last_progress_cycle = record.index;
  }
  const bool stalled = record.index - last_progress_cycle >= options.memory_stall_cycles;
  return AimFromMemory(record.pose_start_W, goal_W, stalled, record);
}

double Navigator::Impl::EnclosureClearance_m() const {
  return setup.robot_radius_m - enclosure_map.options().cell_m;
}

MemoryVerdict Navigator::Impl::EnclosureVerdict(const FloorMemory& map,
                                                const Eigen::Vector2d& here_W,
                                                const Eigen::Vector2d& goal_W) const {
  if (!options.use_floor_memory || map.Empty()) return MemoryVerdict::kNoJudgement;
  return JudgeEnclosure(map, here_W, goal_W, EnclosureClearance_m(), options.memory_margin_m,
                        options.memory_unknown_conductivity, options.goal_radius_m);
}

bool Navigator::Impl::EnclosedLongEnough(MemoryVerdict verdict) {
  if (verdict != MemoryVerdict::kEnclosed) {
    enclosed_streak = 0;
    return false;
  }
  if (enclosed_seen_at == enclosure_updates) return false;
  enclosed_seen_at = enclosure_updates;
  return ++enclosed_streak >= options.memory_no_path_cycles;
}

MemoryVerdict Navigator::Impl::AimFromMemory(const nav::Pose2& here, const Eigen::Vector2d& goal_W,
                                             bool steer, CycleRecord& record) {
  record.aim_W = goal_W;
  record.aim_is_goal = true;
  const Eigen::Vector2d here_W(here.x_m, here.y_m);
  const MemoryVerdict verdict = EnclosureVerdict(enclosure_map, here_W, goal_W);
  if (verdict == MemoryVerdict::kEnclosed || floor_map.Empty()) return verdict;
  if (!steer) return verdict;
  const MemoryGrid g = MemoryGridBetween(
      floor_map, here_W, goal_W, setup.robot_radius_m + options.clearance_margin_m,
      options.memory_margin_m, options.memory_unknown_conductivity, options.goal_radius_m);
  const FloorWindow& w = g.window;
  const std::optional<nav::GridCell> start = g.start, goal = g.goal;
  if (!start || !goal || *start == *goal) return verdict;  // no steering
  if (LineOfSight(w.conductivity, *start, *goal)) return verdict;
  const nav::PlanResult plan = memory_planner->Plan(w.conductivity, *start, *goal);
  if (plan.status != nav::PlanStatus::kOk) return verdict;
  for (const nav::GridCell& c : plan.turning_points) record.memory_path_W.push_back(w.CentreOf(c));
  nav::GridCell aim = *start;
  bool in_sight = true;
  double along_m = 0.0;
  for (std::size_t i = 1; i < plan.points.size(); ++i) {
    const nav::GridCell c = plan.points[i];
    along_m += w.cell_m * std::hypot(c.x - plan.points[i - 1].x, c.y - plan.points[i - 1].y);
    in_sight = in_sight && LineOfSight(w.conductivity, *start, c);
    if (!in_sight && along_m > options.memory_min_aim_m) break;
    aim = c;
  }
  if (aim == *goal) return verdict;
  record.aim_W = w.CentreOf(aim);
  record.aim_is_goal = false;
  return verdict;
}
}  // namespace fbn::robot
