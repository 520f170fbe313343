#pragma once
/// @file
/// Driving a Robot through a motion script ("translate 1.0; rotate 90deg; wait 1s; halt"),
/// through the HAL — the same on the simulator and on hardware.

#include <functional>
#include <vector>

#include "nav/pose2.h"
#include "robot/hal.h"
#include "sim/motion_script.h"

namespace fbn::robot {

struct DriveStepResult {
  sim::MotionStep step;
  MotionResult result;
  nav::Pose2 odometry_W;  ///< after the step
};

struct DriveOptions {
  /// Longest a translate, rotate or halt step may take before it counts as a timeout.
  double step_timeout_s = 60.0;
};

/// Runs the steps in order: each translate/rotate is started and waited for; halt halts and
/// waits; wait lets its time pass. Stops after the first step that does not end kDone (a bump, a
/// timeout, a fault). on_step, if set, sees each result as it comes. Returns the steps that ran.
std::vector<DriveStepResult> DriveScript(
    Robot& robot, const std::vector<sim::MotionStep>& steps, const DriveOptions& options = {},
    const std::function<void(const DriveStepResult&)>& on_step = {});

}  // namespace fbn::robot
