#include "robot/hal/drive.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace fbn::robot {

std::vector<DriveStepResult> DriveScript(
    Robot& robot, const std::vector<nav::MotionStep>& steps, const DriveOptions& options,
    const std::function<void(const DriveStepResult&)>& on_step) {
  if (!(std::isfinite(options.step_timeout_s) && options.step_timeout_s > 0.0 &&
        options.step_timeout_s <= kMaxStepTimeout_s)) {
    throw std::invalid_argument("DriveScript: step_timeout_s must lie in (0, " +
                                std::to_string(kMaxStepTimeout_s) + "], got " +
                                std::to_string(options.step_timeout_s));
  }
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const std::string problem = nav::MotionStepProblem(steps[i]);
    if (!problem.empty()) {
      throw std::invalid_argument("DriveScript: step " + std::to_string(i + 1) + ": expected " +
                                  problem);
    }
  }
  std::vector<DriveStepResult> results;
  for (const nav::MotionStep& step : steps) {
    DriveStepResult r;
    r.step = step;
    HalStatus started;
    switch (step.kind) {
      case nav::MotionKind::kTranslate:
        started = robot.TranslateRelative(step.value);
        break;
      case nav::MotionKind::kRotate:
        started = robot.RotateRelative(step.value);
        break;
      case nav::MotionKind::kHalt:
        started = robot.Halt();
        break;
      case nav::MotionKind::kWait:
        break;
    }
    if (!started.ok()) {
      robot.Halt();
      r.result = {MotionOutcome::kFault, std::nullopt, started};
    } else if (step.kind == nav::MotionKind::kWait) {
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
