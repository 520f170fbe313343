// Plan: the source, the goal or its stand-in and the plan on one view's planning grid, with a
// second try at the tight margin.
#include <algorithm>
#include <cmath>
#include <limits>

#include "nav/pose2.h"
#include "robot/navigator/navigator_impl.h"

namespace fbn::robot {
namespace {

// The conducting cell of `source`'s 8-connected region (no corner cutting) of least d2 (a squared
// distance to where the robot wants to go); nullopt when the source does not conduct.
std::optional<nav::GridCell> NearestReachable(const cv::Mat& grid, nav::GridCell source,
                                              const std::function<double(nav::GridCell)>& d2) {
  std::optional<nav::GridCell> best;
  double best_d2 = 0.0;
  ForEachReachable(grid, source, [&](nav::GridCell c) {
    const double d = d2(c);
    if (!best || d < best_d2) {
      best = c;
      best_d2 = d;
    }
    return true;
  });
  return best;
}

}  // namespace

std::optional<nav::GridCell> SourceCell(const cv::Mat& grid, double band, double width,
                                        const std::function<bool(nav::GridCell)>& acceptable) {
  const int cx = grid.cols / 2, bottom = grid.rows - 1;
  const int max_dy = static_cast<int>(band * grid.rows),
            max_dx = static_cast<int>(width * grid.cols);
  std::optional<nav::GridCell> best;
  double best_d2 = 0.0;
  for (int dy = 0; dy <= max_dy; ++dy) {
    for (int dx = -max_dx; dx <= max_dx; ++dx) {
      const nav::GridCell c{cx + dx, bottom - dy};
      if (!nav::IsConducting(grid, c)) continue;
      const double d2 = double(dx) * dx + double(dy) * dy;
      if (best && d2 >= best_d2) continue;
      if (acceptable && !acceptable(c)) continue;
      best = c;
      best_d2 = d2;
    }
  }
  return best;
}

Navigator::Impl::ViewPlan Navigator::Impl::PlanOnView(CycleRecord& record,
                                                      const nav::Pose2& pose1_W,
                                                      Clock::time_point& t) {
  const nav::Pose2 here = Pose();
  const Eigen::Vector2d here_W(here.x_m, here.y_m);
  const cv::Size grid = record.plan_grid.size();
  // The first leg's clearance from remembered contacts; the tight try takes off the margin's
  // difference too.
  double leg_clearance_m = options.leg_clearance_m;
  const auto find_source = [&] {
    return SourceCell(
        record.plan_grid, options.source_band, options.source_width, [&](nav::GridCell c) {
          // Known free floor only: unknown cells conduct too, but a source under an unseen
          // obstacle face would start the path inside it.
          if (record.plan_grid.at<double>(c.y, c.x) < options.source_min_conductivity) {
            return false;
          }
          const std::optional<Eigen::Vector2d> p_B1 = CellToFloor_B(c);
          if (!p_B1) return false;
          const Eigen::Vector3d p_W =
              nav::RobotInWorld(pose1_W) * Eigen::Vector3d(p_B1->x(), p_B1->y(), 0);
          return LegClearOf(memory_W, here_W, p_W.head<2>(), leg_clearance_m) &&
                 LegClearOf(last_view_W, here_W, p_W.head<2>(), leg_clearance_m);
        });
  };
  const Eigen::Vector2d goal_B1 = WorldToBase(pose1_W, record.aim_W);
  const double goal_distance = goal_B1.norm();
  const auto [goal_cell, goal_in_view] = FloorToCell(goal_B1, grid);
  record.goal_is_final = record.aim_is_goal && goal_in_view &&
                         goal_distance <= options.look_ahead_m &&
                         !Occluded(record, goal_B1, goal_cell);
  nav::GridCell target = goal_cell;
  if (!record.goal_is_final) {
    const Eigen::Vector2d ahead =
        goal_B1.normalized() * std::min(goal_distance, options.look_ahead_m);
    target = FloorToCell(ahead, grid).first;
  }
  // Stand-in goals: the reachable cell whose floor point is nearest the goal itself (so an
  // obstacle in the way is passed at its side, not faced).
  const auto toward_goal = [&](nav::GridCell c) {
    const std::optional<Eigen::Vector2d> p = CellToFloor_B(c);
    return p ? (*p - goal_B1).squaredNorm() : std::numeric_limits<double>::infinity();
  };
  // The source and the plan on the record's grid: to the final goal, or to the stand-in goal
  // when the goal is not final or cannot be reached.
  const auto attempt = [&] {
    ViewPlan a;
    a.target = target;
    a.source = find_source();
    if (!a.source) return a;
    record.source = *a.source;
    record.goal = record.goal_is_final
                      ? target
                      : *NearestReachable(record.plan_grid, record.source, toward_goal);
    a.first = planner->Plan(record.plan_grid, record.source, record.goal);
    a.plan = a.first;
    if (a.first.status != nav::PlanStatus::kOk && record.goal_is_final) {
      a.final_failed = true;
      record.goal = *NearestReachable(record.plan_grid, record.source, toward_goal);
      a.plan = planner->Plan(record.plan_grid, record.source, record.goal);
    }
    return a;
  };
  ViewPlan a = attempt();
  if (!Drivable(a, record) && options.tight_clearance_margin_m < options.clearance_margin_m) {
    // A gap narrower than twice the radius plus clearance_margin_m: try the tight margin.
    record.stage_ms["plan"] += MillisecondsSince(t);
    if (!tight_enlarger) {
      tight_enlarger.emplace(camera.model(), floor_C,
                             setup.robot_radius_m + options.tight_clearance_margin_m,
                             options.enlargement);
    }
    EnlargeAndGrid(camera.model(), floor_C, options, *tight_enlarger, record);
    t = Clock::now();
    BlockBumps(record.plan_grid, pose1_W);
    record.tight_clearance = true;
    leg_clearance_m = std::max(0.0, options.leg_clearance_m - (options.clearance_margin_m -
                                                               options.tight_clearance_margin_m));
    a = attempt();
  }
  LastViewContacts(record, pose1_W);
  return a;
}

bool Navigator::Impl::Drivable(const ViewPlan& plan, const CycleRecord& record) const {
  return plan.source && plan.plan.status == nav::PlanStatus::kOk && !(record.goal == record.source);
}

bool Navigator::Impl::Occluded(const CycleRecord& record, const Eigen::Vector2d& goal_B,
                               nav::GridCell cell) const {
  const Eigen::Vector3d X_C = setup.X_BC.inverse() * Eigen::Vector3d(goal_B.x(), goal_B.y(), 0.0);
  const int f = options.plan_downsample;
  std::vector<float> depths;
  for (int l = (cell.y - 1) * f; l < (cell.y + 2) * f; ++l) {
    for (int k = (cell.x - 1) * f; k < (cell.x + 2) * f; ++k) {
      if (l < 0 || k < 0 || l >= record.depth.depth_m.rows || k >= record.depth.depth_m.cols) {
        continue;
      }
      const float z = record.depth.depth_m.at<float>(l, k);
      if (z != nav::kInvalidDepth_m) depths.push_back(z);
    }
  }
  if (depths.empty()) return false;
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  return depths[depths.size() / 2] < options.occlusion_depth_fraction * X_C.z();
}

std::pair<nav::GridCell, bool> Navigator::Impl::FloorToCell(const Eigen::Vector2d& p_B,
                                                            const cv::Size& grid) const {
  const nav::PinholeCamera& model = camera.model();
  const Eigen::Vector3d X_C = setup.X_BC.inverse() * Eigen::Vector3d(p_B.x(), p_B.y(), 0.0);
  double k = model.c_x_px(), l = model.height_px() - 1.0;
  bool inside = false;
  if (X_C.z() > 1e-6) {
    k = model.alpha_x_px() * X_C.x() / X_C.z() + model.c_x_px();
    l = model.alpha_y_px() * X_C.y() / X_C.z() + model.c_y_px();
    inside = k >= 0 && l >= 0 && k <= model.width_px() - 1.0 && l <= model.height_px() - 1.0;
  }
  const int f = options.plan_downsample;
  const int x = std::clamp(static_cast<int>(std::lround((k + 0.5) / f - 0.5)), 0, grid.width - 1);
  const int y = std::clamp(static_cast<int>(std::lround((l + 0.5) / f - 0.5)), 0, grid.height - 1);
  return {{x, y}, inside};
}
}  // namespace fbn::robot
