#include "robot/drive.h"

namespace fbn::robot {

std::vector<DriveStepResult> DriveScript(
    Robot& robot, const std::vector<sim::MotionStep>& steps, const DriveOptions& options,
    const std::function<void(const DriveStepResult&)>& on_step) {
  std::vector<DriveStepResult> results;
  for (const sim::MotionStep& step : steps) {
    DriveStepResult r;
    r.step = step;
    HalStatus started;
    switch (step.kind) {
      case sim::MotionKind::kTranslate:
        started = robot.TranslateRelative(step.value);
        break;
      case sim::MotionKind::kRotate:
        started = robot.RotateRelative(step.value);
        break;
      case sim::MotionKind::kHalt:
        started = robot.Halt();
        break;
      case sim::MotionKind::kWait:
        break;
    }
    if (!started.ok()) {
      robot.Halt();
      r.result = {MotionOutcome::kFault, std::nullopt, started};
    } else if (step.kind == sim::MotionKind::kWait) {
      r.result = robot.Wait(step.value);
    } else {
      r.result = robot.WaitUntilIdle(options.step_timeout_s);
    }
    r.odometry_W = robot.odometry_pose();
    results.push_back(r);
    if (on_step) on_step(r);
    if (r.result.outcome != MotionOutcome::kDone) break;
  }
  return results;
}

}  // namespace fbn::robot
