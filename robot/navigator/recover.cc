// Recover: search turns when a view gives no way, the end of a search that has turned a full
// circle, and the no-path judgement on a goal the views keep showing unreachable.
#include <cmath>

#include "robot/navigator/navigator_impl.h"

namespace fbn::robot {

bool Navigator::Impl::SearchTurn(CycleRecord& record) {
  record.kind = CycleKind::kSearchTurn;
  if (ViewUsable(record)) ++usable_search_views;
  double left = 0.0, right = 0.0;
  const cv::Mat& g = record.plan_grid;
  for (int y = g.rows - 1 - static_cast<int>(options.source_band * g.rows); y >= 0 && y < g.rows;
       ++y) {
    for (int x = 0; x < g.cols; ++x) (x < g.cols / 2 ? left : right) += g.at<double>(y, x);
  }
  // A search keeps turning the way it started, so it sweeps instead of rocking.
  if (!searching) search_sign = left >= right ? 1 : -1;
  const double turn = search_sign * options.search_turn_rad;
  record.commands = {{nav::MotionCommand::Kind::kRotate, turn}};
  const MotionResult m = Drive(record.commands.front(), record);
  record.commands_driven = 1;
  search_pending = true;
  ++search_turns;
  record_status = m.status;
  return m.outcome != MotionOutcome::kFault;
}

Navigator::Impl::Step Navigator::Impl::ContinueSearch(CycleRecord& record) {
  searching = search_pending;
  search_pending = false;
  if (!searching) {
    search_turns = 0;
    usable_search_views = 0;
  }
  if (search_turns * options.search_turn_rad < 2.0 * M_PI) return GoOn();
  if (usable_search_views > 0) return NoPath(record);
  record.kind = CycleKind::kViewsUnusable;
  Emit(record);
  return EndRun(NavigationOutcome::kViewsUnusable);
}

Navigator::Impl::Step Navigator::Impl::SearchOrFault(CycleRecord& record) {
  if (!SearchTurn(record)) return Faulted(record, record_status);
  Emit(record);
  return NextCycle();
}

Navigator::Impl::Step Navigator::Impl::JudgePlan(const ViewPlan& plan, MemoryVerdict memory,
                                                 CycleRecord& record, Clock::time_point t) {
  if (!plan.source) {
    record.stage_ms["plan"] += MillisecondsSince(t);
    return SearchOrFault(record);
  }
  if (plan.final_failed) {
    // The visible goal cannot be reached from here: say so when it persists and the floor
    // memory, which has more than this view, shows no way either (a view's false alarms on the
    // far floor can wall a goal in); meanwhile go as near as this view allows.
    if (ViewUsable(record) && ++no_path_streak >= options.no_path_cycles &&
        memory != MemoryVerdict::kWay) {
      record.plan = plan.first;
      record.goal = plan.target;
      record.stage_ms["plan"] += MillisecondsSince(t);
      return NoPath(record);
    }
  } else if (plan.first.status == nav::PlanStatus::kOk) {
    no_path_streak = 0;
  }
  record.plan = plan.plan;
  record.stage_ms["plan"] += MillisecondsSince(t);
  if (!Drivable(plan, record)) return SearchOrFault(record);
  return GoOn();
}

}  // namespace fbn::robot
