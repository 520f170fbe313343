#pragma once
/// @file
/// Motion scripts: a line of robot motions separated by ';', e.g.
/// "rotate -90deg; translate 0.05; rotate 90deg; wait 0.5s; halt".
///
/// Grammar (keywords and units lower case; the unit may touch the number or follow it):
///   script    := step (';' step)* [';']
///   step      := 'translate' distance | 'rotate' angle | 'wait' duration | 'halt'
///   distance  := number ['m' | 'cm' | 'mm']   metres when bare; negative: backwards
///   angle     := number ('deg' | 'rad')       a unit is required; counter-clockwise positive
///   duration  := number ['s']                 seconds, ≥ 0
///   number    := a finite decimal, optional sign, optional exponent (1e-3)
/// A single trailing ';' is allowed; empty steps between separators are errors, and so is a
/// script with no step.
///
/// Magnitudes are limited (kMaxTranslate_m, kMaxRotate_rad, kMaxWait_s): a step beyond them is
/// an error naming the step and the column of its number.

#include <cstddef>
#include <functional>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sim/world.h"

namespace fbn::sim {

/// The longest translate step, metres either way: more than the diagonal of the largest room a
/// scene may have (kMaxRoomSide_m = 20 m sides: 28.3 m), so no room holds a longer straight move.
inline constexpr double kMaxTranslate_m = 30.0;
/// The largest rotate step, radians either way: ten turns (3600°), 42 s at the B12's default
/// 1.5 rad/s, inside the default 60 s step timeout.
inline constexpr double kMaxRotate_rad = 20.0 * std::numbers::pi;
/// The longest wait step, seconds of (simulated) time: the default step timeout, so no step of
/// a script lasts longer than a minute.
inline constexpr double kMaxWait_s = 60.0;

enum class MotionKind { kTranslate, kRotate, kHalt, kWait };

/// One parsed step. value is metres (translate), radians (rotate), seconds (wait), 0 (halt).
struct MotionStep {
  MotionKind kind = MotionKind::kHalt;
  double value = 0.0;
};

/// Bad motion script. what() reads
/// "motion step N (column C): 'STEP TEXT': what was expected", N and C 1-based.
class MotionScriptError : public std::runtime_error {
 public:
  MotionScriptError(int step_number, int column, std::string step_text, std::string message);
  int step_number() const { return step_number_; }
  int column() const { return column_; }
  const std::string& step_text() const { return step_text_; }

 private:
  int step_number_;
  int column_;
  std::string step_text_;
};

/// Parses a script (grammar above). Throws MotionScriptError at the first bad step.
std::vector<MotionStep> ParseMotionScript(std::string_view script);

/// Empty when the step is within the limits above (|translate| ≤ kMaxTranslate_m, |rotate| ≤
/// kMaxRotate_rad, 0 ≤ wait ≤ kMaxWait_s, finite); otherwise what is wrong with it, e.g.
/// "a distance of at most 30 m either way, found 1e+308 m".
std::string MotionStepProblem(const MotionStep& step);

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
