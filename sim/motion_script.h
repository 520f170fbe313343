#pragma once
/// @file
/// Motion scripts (nav/motion_script.h) run on the simulated B12: each step as a relative move of
/// the world's axes, until the robot rests, a bump, or the step's timeout.

#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

#include "nav/motion_script.h"
#include "sim/world.h"

namespace fbn::sim {

using nav::kMaxRotate_rad;
using nav::kMaxTranslate_m;
using nav::kMaxWait_s;
using nav::MotionKind;
using nav::MotionScriptError;
using nav::MotionStep;
using nav::MotionStepProblem;
using nav::ParseMotionScript;

enum class MotionOutcome {
  kReached,  ///< the step finished (a wait: its time passed)
  kBumped,   ///< a bump switch closed; the run stops here
  kTimeout,  ///< the step did not finish in time; the robot is halted and the run stops here
};

struct MotionStepResult {
  std::size_t index = 0;  ///< 0-based index into the steps
  MotionStep step;
  MotionOutcome outcome = MotionOutcome::kReached;
  std::optional<BumpEvent> bump;  ///< set iff outcome == kBumped
  double start_time_s = 0.0;
  double end_time_s = 0.0;
  Pose2 ground_truth_pose_W;  ///< at the end of the step
  Pose2 odometry_pose_W;      ///< at the end of the step
};

struct MotionRunOptions {
  /// Longest simulated time one translate, rotate or halt step may take; positive and finite.
  double step_timeout_s = 60.0;
};

/// Runs the steps in order on the world: translate and rotate as relative moves at the current
/// limits, halt as Halt(), each run until the robot rests; wait steps the world for the duration
/// rounded up to whole physics steps. After each step, on_step (if set) gets its result. Stops
/// after the first bumped or timed-out step. Returns the results of the steps that ran. Every
/// step therefore ends within max(step_timeout_s, kMaxWait_s) of simulated time. Throws
/// std::invalid_argument, before running any, for a step outside the limits (MotionStepProblem)
/// or a step timeout that is not positive and finite.
std::vector<MotionStepResult> RunMotionScript(
    World& world, const std::vector<MotionStep>& steps,
    const std::function<void(const MotionStepResult&)>& on_step = {},
    const MotionRunOptions& options = {});

}  // namespace fbn::sim
