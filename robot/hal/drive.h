#pragma once
/// @file
/// Driving a Robot through a motion script ("translate 1.0; rotate 90deg; wait 1s; halt"),
/// through the HAL — the same on the simulator and on hardware.

#include <functional>
#include <vector>

#include "nav/motion_script.h"
#include "nav/pose2.h"
#include "robot/hal/hal.h"

namespace fbn::robot {

struct DriveStepResult {
  nav::MotionStep step;
  MotionResult result;
  nav::Pose2 odometry_W;  ///< after the step
};

/// The longest step timeout a drive may be given, seconds: ten minutes. In the simulator the
/// heaviest scene measured (kMaxObstacles movable boxes started in one overlapping pile) steps
/// 600 s of simulated time in 8 s of wall time; an empty room in 0.1 s (docs/cli.md).
inline constexpr double kMaxStepTimeout_s = 600.0;

struct DriveOptions {
  /// Longest a translate, rotate or halt step may take before it counts as a timeout; in
  /// (0, kMaxStepTimeout_s].
  double step_timeout_s = 60.0;
};

/// Runs the steps in order: each translate/rotate is started and waited for; halt halts and
/// waits; wait lets its time pass. Stops after the first step that does not end kDone (a bump, a
/// timeout, a fault). on_step, if set, sees each result as it comes. Returns the steps that ran;
/// every one of them ended within max(step_timeout_s, nav::kMaxWait_s) of (simulated) time.
/// Throws std::invalid_argument, before moving, for a step outside the motion limits
/// (nav::MotionStepProblem) or a step timeout outside (0, kMaxStepTimeout_s].
std::vector<DriveStepResult> DriveScript(
    Robot& robot, const std::vector<nav::MotionStep>& steps, const DriveOptions& options = {},
    const std::function<void(const DriveStepResult&)>& on_step = {});

}  // namespace fbn::robot
