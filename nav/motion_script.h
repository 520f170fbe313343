#pragma once
/// @file
/// Motion scripts, the B12's commands as text: a line of robot motions separated by ';', e.g.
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

#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace fbn::nav {

/// The longest translate step, metres either way: more than the diagonal of the largest room a
/// scene may have (sim::kMaxRoomSide_m = 20 m sides: 28.3 m), so no room holds a longer straight
/// move.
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

}  // namespace fbn::nav
