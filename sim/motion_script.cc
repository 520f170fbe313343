#include "sim/motion_script.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace fbn::sim {
namespace {

/// A wait shorter than a physics step by this fraction of a step still takes no step.
constexpr double kWaitStepRounding = 1e-9;

std::string FormatNumber(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

}  // namespace

std::vector<MotionStepResult> RunMotionScript(
    World& world, const std::vector<MotionStep>& steps,
    const std::function<void(const MotionStepResult&)>& on_step, const MotionRunOptions& options) {
  if (!(std::isfinite(options.step_timeout_s) && options.step_timeout_s > 0.0)) {
    throw std::invalid_argument(
        "RunMotionScript: step_timeout_s must be positive and finite, got " +
        FormatNumber(options.step_timeout_s));
  }
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const std::string problem = MotionStepProblem(steps[i]);
    if (!problem.empty()) {
      throw std::invalid_argument("RunMotionScript: step " + std::to_string(i + 1) + ": expected " +
                                  problem);
    }
  }
  std::vector<MotionStepResult> results;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    MotionStepResult result;
    result.index = i;
    result.step = steps[i];
    result.start_time_s = world.time_s();
    RunResult run;
    switch (steps[i].kind) {
      case MotionKind::kTranslate:
        world.TranslateRelative(steps[i].value);
        run = world.RunUntilIdle(options.step_timeout_s);
        break;
      case MotionKind::kRotate:
        world.RotateRelative(steps[i].value);
        run = world.RunUntilIdle(options.step_timeout_s);
        break;
      case MotionKind::kHalt:
        world.Halt();
        run = world.RunUntilIdle(options.step_timeout_s);
        break;
      case MotionKind::kWait: {
        const double step_count = std::ceil(steps[i].value / world.step_s() - kWaitStepRounding);
        for (double k = 0.0; k < step_count; k += 1.0) {
          if (std::optional<BumpEvent> bump = world.Step()) {
            run.outcome = RunOutcome::kBumped;
            run.bump = bump;
            break;
          }
        }
        break;
      }
    }
    switch (run.outcome) {
      case RunOutcome::kDone:
        result.outcome = MotionOutcome::kReached;
        break;
      case RunOutcome::kBumped:
        result.outcome = MotionOutcome::kBumped;
        result.bump = run.bump;
        break;
      case RunOutcome::kTimeout:
        result.outcome = MotionOutcome::kTimeout;
        world.Halt();
        break;
    }
    result.end_time_s = world.time_s();
    result.ground_truth_pose_W = world.ground_truth_pose();
    result.odometry_pose_W = world.odometry_pose();
    results.push_back(result);
    if (on_step) on_step(result);
    if (result.outcome != MotionOutcome::kReached) break;
  }
  return results;
}

}  // namespace fbn::sim
