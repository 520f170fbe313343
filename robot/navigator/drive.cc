// Drive: every motion of the cycle through the HAL (the turn to the aim, the baseline move, the
// plan's legs), with the bump's back-off and the memories' updates after each motion.
#include <cmath>

#include "robot/navigator/navigator_impl.h"

namespace fbn::robot {

MotionResult Navigator::Impl::Drive(const nav::MotionCommand& command, CycleRecord& record) {
  if (stopped()) return {MotionOutcome::kFault, std::nullopt, {HalError::kInterrupted, "stopped"}};
  const HalStatus started = command.kind == nav::MotionCommand::Kind::kRotate
                                ? robot.RotateRelative(command.value)
                                : robot.TranslateRelative(command.value);
  if (!started.ok()) return {MotionOutcome::kFault, std::nullopt, started};
  const nav::Pose2 odometry_before = robot.odometry_pose();
  const nav::Pose2 before = estimate.Corrected(odometry_before);
  MotionResult result = robot.WaitUntilIdle(options.motion_timeout_s);
  last_motion_end_s = result.end_time_s;
  estimate.Travelled(odometry_before, robot.odometry_pose());
  if (result.outcome == MotionOutcome::kDone) {
    const nav::Pose2 after = Pose();
    Forget({before.x_m, before.y_m}, {after.x_m, after.y_m});
    for (FloorMemory* map : {&floor_map, &enclosure_map}) {
      map->MarkSwept({before.x_m, before.y_m}, {after.x_m, after.y_m},
                     setup.robot_radius_m - options.contacts.swept_margin_m);
    }
  }
  if (result.outcome == MotionOutcome::kBumped) {
    ++bumps;
    record.bump = result.bump;
    if (result.bump) RememberBump(*result.bump);
    if (command.kind == nav::MotionCommand::Kind::kTranslate && options.retreat_m > 0.0) {
      const double back = command.value > 0.0 ? -options.retreat_m : options.retreat_m;
      const nav::Pose2 odometry_bumped = robot.odometry_pose();
      if (robot.TranslateRelative(back).ok()) {
        last_motion_end_s = robot.WaitUntilIdle(options.motion_timeout_s).end_time_s;
      }
      estimate.Travelled(odometry_bumped, robot.odometry_pose());
    }
  }
  return result;
}

Navigator::Impl::Step Navigator::Impl::Failed(CycleRecord& record, const MotionResult& motion) {
  record.kind = CycleKind::kMotionFailed;
  Emit(record);
  if (motion.outcome != MotionOutcome::kFault) return NextCycle();
  run_result.status = motion.status;
  return EndRun(NavigationOutcome::kFault);
}

Navigator::Impl::Step Navigator::Impl::Faulted(CycleRecord& record, const HalStatus& status) {
  run_result.status = status;
  Emit(record);
  return EndRun(NavigationOutcome::kFault);
}

Navigator::Impl::Step Navigator::Impl::TurnToAim(CycleRecord& record) {
  const Eigen::Vector2d aim_B = WorldToBase(record.pose_start_W, record.aim_W);
  const double bearing = std::atan2(aim_B.y(), aim_B.x());
  if (searching || std::abs(bearing) <= options.max_goal_bearing_rad) return GoOn();
  record.kind = CycleKind::kTurnToGoal;
  record.commands = {{nav::MotionCommand::Kind::kRotate, bearing}};
  const MotionResult m = Drive(record.commands.front(), record);
  record.commands_driven = 1;
  if (m.outcome == MotionOutcome::kFault || m.outcome == MotionOutcome::kTimeout) {
    return Failed(record, m);
  }
  Emit(record);
  return NextCycle();
}

Navigator::Impl::Step Navigator::Impl::DriveBaseline(double baseline_m, CycleRecord& record) {
  const nav::MotionCommand baseline[] = {{nav::MotionCommand::Kind::kRotate, side * M_PI / 2.0},
                                         {nav::MotionCommand::Kind::kTranslate, baseline_m},
                                         {nav::MotionCommand::Kind::kRotate, -side * M_PI / 2.0}};
  side = -side;
  for (int step = 0; step < 3; ++step) {
    const MotionResult m = Drive(baseline[step], record);
    if (m.outcome == MotionOutcome::kDone) continue;
    const Step failed = Failed(record, m);
    if (m.outcome == MotionOutcome::kBumped) {
      // No room to the side here: face the way the robot came and back off along it.
      if (step >= 1) Drive({nav::MotionCommand::Kind::kRotate, baseline[2].value}, record);
      Drive({nav::MotionCommand::Kind::kTranslate, -options.retreat_m}, record);
    }
    return failed;
  }
  return GoOn();
}

Navigator::Impl::Step Navigator::Impl::DrivePlan(double budget_m, CycleRecord& record) {
  double driven_m = 0.0;
  for (const nav::MotionCommand& planned : record.commands) {
    nav::MotionCommand c = planned;
    if (c.kind == nav::MotionCommand::Kind::kTranslate) {
      c.value = std::min(c.value, budget_m - driven_m);
      if (c.value <= 1e-6) break;
      driven_m += c.value;
    }
    const MotionResult m = Drive(c, record);
    ++record.commands_driven;
    if (m.outcome == MotionOutcome::kFault) return Failed(record, m);
    if (m.outcome != MotionOutcome::kDone) break;
  }
  Emit(record);
  return NextCycle();
}

}  // namespace fbn::robot
