#include "sim/motion_script.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "tests/sim/test_scenes.h"

namespace fbn::sim {
namespace {

using test::kDegToRad;

/// Parsed values go through one multiplication by a unit factor.
constexpr double kParseTolerance = 1e-15;
constexpr double kExactPose_m = 1e-9;
constexpr double kExactYaw_rad = 1e-9;

TEST(ParseMotionScript, ReadsTheExampleScript) {
  const std::vector<MotionStep> steps =
      ParseMotionScript("rotate -90deg; translate 0.05; rotate 90deg");
  ASSERT_EQ(steps.size(), 3u);
  EXPECT_EQ(steps[0].kind, MotionKind::kRotate);
  EXPECT_NEAR(steps[0].value, -std::numbers::pi / 2.0, kParseTolerance);
  EXPECT_EQ(steps[1].kind, MotionKind::kTranslate);
  EXPECT_EQ(steps[1].value, 0.05);
  EXPECT_EQ(steps[2].kind, MotionKind::kRotate);
  EXPECT_NEAR(steps[2].value, std::numbers::pi / 2.0, kParseTolerance);
}

TEST(ParseMotionScript, AcceptsEveryUnitSpelling) {
  const std::vector<MotionStep> steps = ParseMotionScript(
      "translate 5cm; translate 20 mm;translate 1.5 m ; translate -0.5;translate +1e-2\n"
      "; rotate 1.5rad; rotate +45 deg; rotate -.5rad; wait 2; wait 0.25s; wait 1 s; halt;");
  const std::vector<MotionStep> expected = {{MotionKind::kTranslate, 0.05},
                                            {MotionKind::kTranslate, 0.02},
                                            {MotionKind::kTranslate, 1.5},
                                            {MotionKind::kTranslate, -0.5},
                                            {MotionKind::kTranslate, 0.01},
                                            {MotionKind::kRotate, 1.5},
                                            {MotionKind::kRotate, 45 * kDegToRad},
                                            {MotionKind::kRotate, -0.5},
                                            {MotionKind::kWait, 2.0},
                                            {MotionKind::kWait, 0.25},
                                            {MotionKind::kWait, 1.0},
                                            {MotionKind::kHalt, 0.0}};
  ASSERT_EQ(steps.size(), expected.size());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    EXPECT_EQ(steps[i].kind, expected[i].kind) << "step " << i + 1;
    EXPECT_NEAR(steps[i].value, expected[i].value, kParseTolerance) << "step " << i + 1;
  }
}

struct Malformed {
  std::string script;
  int step_number;
  std::string offending;  ///< the text the column must point at ("" : column of the step)
  std::string message_part;
};

class MalformedScriptTest : public ::testing::TestWithParam<Malformed> {};

TEST_P(MalformedScriptTest, ThrowsNamingStepColumnTextAndExpectation) {
  const Malformed& bad = GetParam();
  try {
    ParseMotionScript(bad.script);
    FAIL() << "no error for '" << bad.script << "'";
  } catch (const MotionScriptError& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.step_number(), bad.step_number) << message;
    const std::string prefix = "motion step " + std::to_string(bad.step_number) + " (column " +
                               std::to_string(e.column()) + "): '" + e.step_text() + "': ";
    EXPECT_EQ(message.rfind(prefix, 0), 0u) << message;
    EXPECT_NE(message.find(bad.message_part), std::string::npos) << message;
    if (!bad.offending.empty()) {
      const std::size_t at = bad.script.rfind(bad.offending);
      ASSERT_NE(at, std::string::npos);
      EXPECT_EQ(e.column(), static_cast<int>(at) + 1) << message;
      EXPECT_NE(e.step_text().find(bad.offending), std::string::npos) << message;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, MalformedScriptTest,
    ::testing::Values(
        Malformed{"", 1, "", "script is empty"}, Malformed{"  \t ", 1, "", "script is empty"},
        Malformed{"translate 1;; rotate 5deg", 2, "", "expected a step between ';'"},
        Malformed{" ; translate 1", 1, "", "expected a step between ';'"},
        Malformed{"translate 0.5; rotate 90", 2, "90", "rotation needs a unit, deg or rad"},
        Malformed{"rotate 90 degrees", 1, "degrees", "expected an angle unit, deg or rad"},
        Malformed{"drive 1", 1, "drive", "expected translate, rotate, wait or halt"},
        Malformed{"halt; translate", 2, "translate", "expected a distance after 'translate'"},
        Malformed{"translate abc", 1, "abc", "expected a distance as a number, found 'abc'"},
        Malformed{"translate 1km", 1, "km", "expected a length unit, m, cm or mm, found 'km'"},
        Malformed{"translate 1 m 2", 1, "2", "expected the end of the step, found '2'"},
        Malformed{"halt now", 1, "now", "expected nothing after 'halt'"},
        Malformed{"wait -1s", 1, "-1s", "expected a duration of at least 0 s"},
        Malformed{"wait 2 ms", 1, "ms", "expected a time unit, s"},
        Malformed{"rotate -inf deg", 1, "-inf", "as a finite number"},
        Malformed{"rotate nan rad", 1, "nan", "as a number"},
        Malformed{"translate +-1", 1, "+-1", "as a number"},
        Malformed{"Translate 1", 1, "Translate", "expected translate, rotate"}));

TEST(RunMotionScript, RunsEveryStepToItsTarget) {
  const Pose2 start{0.5, -0.5, 0.25};
  World world(test::OpenFloorScene(start));
  const std::vector<MotionStep> steps =
      ParseMotionScript("translate 50cm; rotate 90deg; wait 0.5; translate -0.2; halt");
  std::vector<std::size_t> seen;
  const std::vector<MotionStepResult> results =
      RunMotionScript(world, steps, [&](const MotionStepResult& r) { seen.push_back(r.index); });
  ASSERT_EQ(results.size(), steps.size());
  EXPECT_EQ(seen, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  for (const MotionStepResult& r : results) {
    EXPECT_EQ(r.outcome, MotionOutcome::kReached) << "step " << r.index;
    EXPECT_GE(r.end_time_s, r.start_time_s);
  }
  EXPECT_NEAR(results[2].end_time_s - results[2].start_time_s, 0.5, world.step_s());
  const double yaw = start.yaw_rad + std::numbers::pi / 2.0;
  const double x = start.x_m + 0.5 * std::cos(start.yaw_rad) - 0.2 * std::cos(yaw);
  const double y = start.y_m + 0.5 * std::sin(start.yaw_rad) - 0.2 * std::sin(yaw);
  const Pose2 end = results.back().ground_truth_pose_W;
  EXPECT_NEAR(end.x_m, x, kExactPose_m);
  EXPECT_NEAR(end.y_m, y, kExactPose_m);
  EXPECT_NEAR(end.yaw_rad, yaw, kExactYaw_rad);
  EXPECT_TRUE(world.idle());
}

TEST(RunMotionScript, StopsAtTheFirstBump) {
  Scene scene = test::OpenFloorScene();
  scene.obstacles.push_back(test::Box(1, {0.0, 0.6}, 0.0, {1.0, 0.2, 0.5}));
  World world(scene);
  const std::vector<MotionStepResult> results =
      RunMotionScript(world, ParseMotionScript("rotate 90deg; translate 2; rotate 90deg"));
  ASSERT_EQ(results.size(), 2u);
  EXPECT_EQ(results[0].outcome, MotionOutcome::kReached);
  EXPECT_EQ(results[1].outcome, MotionOutcome::kBumped);
  ASSERT_TRUE(results[1].bump.has_value());
  // The skirt keeps the start yaw 0, so the box at +y is on the front-left switch.
  EXPECT_EQ(results[1].bump->switch_name, "front_left");
}

TEST(RunMotionScript, StopsAndHaltsOnATimeout) {
  World world(test::OpenFloorScene());
  MotionRunOptions options;
  options.step_timeout_s = 0.5;
  const std::vector<MotionStepResult> results =
      RunMotionScript(world, ParseMotionScript("translate 2; rotate 90deg"), {}, options);
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(results[0].outcome, MotionOutcome::kTimeout);
  EXPECT_NEAR(results[0].end_time_s, options.step_timeout_s, world.step_s());
  EXPECT_EQ(world.RunUntilIdle(options.step_timeout_s).outcome, RunOutcome::kDone);
}

}  // namespace
}  // namespace fbn::sim
