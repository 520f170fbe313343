// Motions that end: relative moves of any finite size plan in constant time per step and end at
// the step timeout; motion scripts refuse magnitudes beyond kMaxTranslate_m, kMaxRotate_rad and
// kMaxWait_s at the number's column; RunMotionScript refuses such steps given in code.
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/motion_script.h"
#include "sim/world.h"
#include "tests/sim/test_scenes.h"

namespace fbn::sim {
namespace {

/// The step timeout of these runs (RunMotionScript's default), simulated seconds.
constexpr double kStepTimeout_s = 60.0;
/// A minute of simulated time on an open floor takes well under a second of wall time; this
/// bound tells "ran to the timeout" from "looped for ever" with a wide margin.
constexpr double kMaxWallTime_s = 10.0;
/// RunUntilIdle checks its timeout once per physics step.
constexpr double kStepSlack_s = 1.0 / 240.0;
constexpr double kDistanceTolerance_m = 1e-6;

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

class HugeMove : public ::testing::TestWithParam<double> {};

// The root cause of fbn issue 17 item 8: the stoppable-speed search stepped a knot index by ±1
// from a closed-form estimate, and for distances of ~1e26 m and up (1e308: an infinite estimate)
// n ± 1 == n, so the first physics step never returned and no timeout could be checked.
TEST_P(HugeMove, TranslateRunsAtTheVelocityLimitUntilTheStepTimeout) {
  World world(test::OpenFloorScene());
  const auto start = std::chrono::steady_clock::now();
  world.TranslateRelative(GetParam());
  const RunResult run = world.RunUntilIdle(kStepTimeout_s);
  EXPECT_LT(SecondsSince(start), kMaxWallTime_s);
  EXPECT_EQ(run.outcome, RunOutcome::kTimeout);
  EXPECT_NEAR(run.time_s, kStepTimeout_s, kStepSlack_s);
  const DriveLimits& limits = world.scene().robot.limits;
  // Accelerating to the limit costs v/(2a) of the time at full speed.
  const double expected_m =
      limits.max_translate_velocity_mps *
      (run.time_s - limits.max_translate_velocity_mps / (2.0 * limits.translate_acceleration_mps2));
  EXPECT_NEAR(world.ground_truth_pose().x_m, expected_m, limits.max_translate_velocity_mps / 240.0);
  EXPECT_NEAR(world.translate_velocity_mps(), limits.max_translate_velocity_mps,
              kDistanceTolerance_m);
}

TEST_P(HugeMove, RotateRunsAtTheVelocityLimitUntilTheStepTimeout) {
  World world(test::OpenFloorScene());
  const auto start = std::chrono::steady_clock::now();
  world.RotateRelative(-GetParam());
  const RunResult run = world.RunUntilIdle(kStepTimeout_s);
  EXPECT_LT(SecondsSince(start), kMaxWallTime_s);
  EXPECT_EQ(run.outcome, RunOutcome::kTimeout);
  EXPECT_NEAR(world.rotate_velocity_radps(), -world.scene().robot.limits.max_rotate_velocity_radps,
              kDistanceTolerance_m);
}

INSTANTIATE_TEST_SUITE_P(Distances, HugeMove,
                         ::testing::Values(1e6, 1e26, 1e30, 1e200,
                                           std::numeric_limits<double>::max()));

TEST(World, NonFiniteRelativeMovesAreRefused) {
  World world(test::OpenFloorScene());
  EXPECT_THROW(world.TranslateRelative(std::numeric_limits<double>::infinity()),
               std::invalid_argument);
  EXPECT_THROW(world.RotateRelative(std::nan("")), std::invalid_argument);
  EXPECT_TRUE(world.idle());
}

TEST(MotionLimits, StepsAtTheLimitsParse) {
  const std::vector<MotionStep> steps = ParseMotionScript(
      "translate 30; translate -3000cm; rotate 3600deg; rotate -62.8rad; wait 60");
  ASSERT_EQ(steps.size(), 5u);
  EXPECT_EQ(steps[0].value, kMaxTranslate_m);
  EXPECT_EQ(steps[1].value, -kMaxTranslate_m);
  EXPECT_NEAR(steps[2].value, kMaxRotate_rad, 1e-12);
  EXPECT_EQ(steps[4].value, kMaxWait_s);
  for (const MotionStep& step : steps) EXPECT_EQ(MotionStepProblem(step), "");
}

struct BeyondLimit {
  std::string script;
  int column;  ///< 1-based, of the step's number
  std::string expected;
};

class MotionBeyondLimit : public ::testing::TestWithParam<BeyondLimit> {};

TEST_P(MotionBeyondLimit, IsRefusedAtTheNumbersColumn) {
  const BeyondLimit& b = GetParam();
  try {
    ParseMotionScript(b.script);
    FAIL() << "accepted: " << b.script;
  } catch (const MotionScriptError& e) {
    EXPECT_EQ(e.step_number(), 2) << e.what();
    EXPECT_EQ(e.column(), b.column) << e.what();
    EXPECT_NE(std::string(e.what()).find(b.expected), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Limits, MotionBeyondLimit,
    ::testing::Values(BeyondLimit{"halt; translate 1e308", 17,
                                  "a distance of at most 30 m either way"},
                      BeyondLimit{"halt; translate -30.001 m", 17, "a distance of at most 30 m"},
                      BeyondLimit{"halt; translate 3001cm", 17, "a distance of at most 30 m"},
                      BeyondLimit{"halt; rotate 1e308deg", 14, "an angle of at most 3600 deg"},
                      BeyondLimit{"halt; rotate -63rad", 14, "an angle of at most 3600 deg"},
                      BeyondLimit{"halt; wait 1e308", 12, "a duration in [0, 60] s"},
                      BeyondLimit{"halt; wait 100000", 12, "a duration in [0, 60] s"},
                      BeyondLimit{"halt;  wait 60.001s", 13, "a duration in [0, 60] s"}));

TEST(MotionLimits, RunMotionScriptRefusesStepsBeyondTheLimitsBeforeMoving) {
  World world(test::OpenFloorScene());
  const std::vector<std::vector<MotionStep>> scripts = {
      {{MotionKind::kTranslate, 0.5}, {MotionKind::kTranslate, 1e308}},
      {{MotionKind::kRotate, std::numeric_limits<double>::infinity()}},
      {{MotionKind::kWait, 1e308}},
      {{MotionKind::kWait, std::nan("")}}};
  for (const std::vector<MotionStep>& steps : scripts) {
    EXPECT_THROW(RunMotionScript(world, steps), std::invalid_argument);
  }
  EXPECT_THROW(RunMotionScript(world, {{MotionKind::kWait, 1.0}}, {}, {.step_timeout_s = 0.0}),
               std::invalid_argument);
  EXPECT_EQ(world.time_s(), 0.0);
}

TEST(MotionLimits, TheLongestWaitTakesExactlyItsSimulatedTime) {
  World world(test::OpenFloorScene());
  const auto start = std::chrono::steady_clock::now();
  const std::vector<MotionStepResult> results =
      RunMotionScript(world, ParseMotionScript("wait 60"));
  EXPECT_LT(SecondsSince(start), kMaxWallTime_s);
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(results[0].outcome, MotionOutcome::kReached);
  EXPECT_NEAR(results[0].end_time_s, kMaxWait_s, 1e-9);
}

}  // namespace
}  // namespace fbn::sim
