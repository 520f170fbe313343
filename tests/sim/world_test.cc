#include "sim/world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/sim/test_scenes.h"

namespace fbn::sim {
namespace {

using test::kDegToRad;

constexpr double kPi = std::numbers::pi;
/// Relative moves are planned to end exactly; this covers floating-point rounding only.
constexpr double kExactPose_m = 1e-9;
constexpr double kExactYaw_rad = 1e-9;
/// The brief's acceptance bounds for a commanded pose.
constexpr double kCommandedPose_m = 1e-3;
constexpr double kCommandedYaw_rad = 0.1 * kDegToRad;
/// Relative slack on limits checked from sampled step velocities (rounding only).
constexpr double kLimitSlack = 1e-9;
/// Deepest allowed penetration of the robot into what it bumped.
constexpr double kMaxPenetration_m = 5e-3;
/// A bump must come from a real touch: the robot's side at most this far from the face.
constexpr double kMaxBumpGap_m = 1.5e-3;
/// The reported contact point lies on the face up to this distance.
constexpr double kContactPointOnFace_m = 5e-3;
constexpr double kLongTimeout_s = 30.0;
/// Zero noise: odometry and ground truth are integrated differently; this covers the rounding.
constexpr double kOdometryMatchesTruth_m = 1e-9;
constexpr double kOdometryMatchesTruth_rad = 1e-9;

double AngleDiff(double a_rad, double b_rad) { return std::remainder(a_rad - b_rad, 2.0 * kPi); }

/// Steps the world for duration_s, returning the ground-truth pose of every step.
std::vector<Pose2> StepFor(World& world, double duration_s) {
  std::vector<Pose2> poses;
  const double end_s = world.time_s() + duration_s;
  while (world.time_s() < end_s - world.step_s() / 2.0) {
    world.Step();
    poses.push_back(world.ground_truth_pose());
  }
  return poses;
}

TEST(BumpSwitchAtBearing, SectorsAreSixtyDegreesCentredOnTheSwitches) {
  EXPECT_EQ(BumpSwitchAtBearing(0.0), 0);
  EXPECT_EQ(BumpSwitchAtBearing(29.0 * kDegToRad), 0);
  EXPECT_EQ(BumpSwitchAtBearing(31.0 * kDegToRad), 1);
  EXPECT_EQ(BumpSwitchAtBearing(-29.0 * kDegToRad), 0);
  EXPECT_EQ(BumpSwitchAtBearing(-31.0 * kDegToRad), 5);
  EXPECT_EQ(BumpSwitchAtBearing(120.0 * kDegToRad), 2);
  EXPECT_EQ(BumpSwitchAtBearing(180.0 * kDegToRad), 3);
  EXPECT_EQ(BumpSwitchAtBearing(-180.0 * kDegToRad), 3);
  EXPECT_EQ(BumpSwitchAtBearing(-120.0 * kDegToRad), 4);
  EXPECT_EQ(BumpSwitchAtBearing(380.0 * kDegToRad), 0);
  EXPECT_EQ(BumpSwitchAtBearing(-400.0 * kDegToRad), 5);
  EXPECT_EQ(kBumpSwitchNames[2], "rear_left");
}

TEST(World, TranslateThenRotateEndsExactlyOnTheCommandedPose) {
  const Pose2 start{0.3, -0.2, 0.5};
  World world(test::OpenFloorScene(start));
  constexpr double kDistance_m = 1.0;
  constexpr double kAngle_rad = 90.0 * kDegToRad;
  world.TranslateRelative(kDistance_m);
  const RunResult translated = world.RunUntilIdle(kLongTimeout_s);
  ASSERT_EQ(translated.outcome, RunOutcome::kDone);
  world.RotateRelative(kAngle_rad);
  ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);

  const Pose2 pose = world.ground_truth_pose();
  const double expected_x = start.x_m + kDistance_m * std::cos(start.yaw_rad);
  const double expected_y = start.y_m + kDistance_m * std::sin(start.yaw_rad);
  const double expected_yaw = start.yaw_rad + kAngle_rad;
  EXPECT_LE(std::hypot(pose.x_m - expected_x, pose.y_m - expected_y), kCommandedPose_m);
  EXPECT_LE(std::abs(AngleDiff(pose.yaw_rad, expected_yaw)), kCommandedYaw_rad);
  EXPECT_NEAR(pose.x_m, expected_x, kExactPose_m);
  EXPECT_NEAR(pose.y_m, expected_y, kExactPose_m);
  EXPECT_NEAR(AngleDiff(pose.yaw_rad, expected_yaw), 0.0, kExactYaw_rad);

  // A trapezoid reaching v: T = d/v + v/a (here d > v²/a), up to one step per ramp.
  const DriveLimits limits;
  const double expected_duration_s =
      kDistance_m / limits.max_translate_velocity_mps +
      limits.max_translate_velocity_mps / limits.translate_acceleration_mps2;
  EXPECT_NEAR(translated.time_s, expected_duration_s, 2.0 * world.step_s());
  EXPECT_EQ(world.bump_mask(), 0);
  EXPECT_EQ(world.collision_count(), 0);
}

TEST(World, BackwardsAndClockwiseMovesEndOnTarget) {
  World world(test::OpenFloorScene({1.0, 2.0, -0.7}));
  world.TranslateRelative(-0.37);
  ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
  world.RotateRelative(-200.0 * kDegToRad);
  ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
  const Pose2 pose = world.ground_truth_pose();
  EXPECT_NEAR(pose.x_m, 1.0 - 0.37 * std::cos(-0.7), kExactPose_m);
  EXPECT_NEAR(pose.y_m, 2.0 - 0.37 * std::sin(-0.7), kExactPose_m);
  EXPECT_NEAR(AngleDiff(pose.yaw_rad, -0.7 - 200.0 * kDegToRad), 0.0, kExactYaw_rad);
  EXPECT_GT(pose.yaw_rad, -kPi);
  EXPECT_LE(pose.yaw_rad, kPi);
}

TEST(World, ANewCommandWhileMovingBlendsAndStillEndsOnTarget) {
  World world(test::OpenFloorScene());
  world.TranslateRelative(1.0);
  StepFor(world, 1.5);  // at full speed now
  const double commanded_at_x = world.ground_truth_pose().x_m;
  world.TranslateRelative(-0.1);  // behind the robot: it brakes, reverses and comes back
  ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
  EXPECT_NEAR(world.ground_truth_pose().x_m, commanded_at_x - 0.1, kExactPose_m);
}

TEST(World, ShortMoveIsATriangularProfile) {
  World world(test::OpenFloorScene());
  constexpr double kDistance_m = 0.05;  // below v²/a: the velocity limit is never reached
  world.TranslateRelative(kDistance_m);
  double peak_mps = 0.0;
  while (world.translating()) {
    world.Step();
    peak_mps = std::max(peak_mps, world.translate_velocity_mps());
  }
  const double a = DriveLimits{}.translate_acceleration_mps2;
  EXPECT_NEAR(world.time_s(), 2.0 * std::sqrt(kDistance_m / a), 2.0 * world.step_s());
  EXPECT_LE(peak_mps, std::sqrt(a * kDistance_m) * (1.0 + kLimitSlack));
  EXPECT_NEAR(world.ground_truth_pose().x_m, kDistance_m, kExactPose_m);
}

TEST(World, VelocityAndAccelerationLimitsAreRespected) {
  World world(test::OpenFloorScene());
  constexpr double kTranslateVelocity_mps = 0.25;
  constexpr double kTranslateAcceleration_mps2 = 0.3;
  constexpr double kRotateVelocity_radps = 0.8;
  constexpr double kRotateAcceleration_radps2 = 1.2;
  world.SetTranslateVelocity(kTranslateVelocity_mps);
  world.SetTranslateAcceleration(kTranslateAcceleration_mps2);
  world.SetRotateVelocity(kRotateVelocity_radps);
  world.SetRotateAcceleration(kRotateAcceleration_radps2);
  EXPECT_EQ(world.translate_velocity_limit_mps(), kTranslateVelocity_mps);
  EXPECT_EQ(world.rotate_acceleration_limit_radps2(), kRotateAcceleration_radps2);

  const double dt = world.step_s();
  world.TranslateRelative(1.2);
  Pose2 previous = world.ground_truth_pose();
  double previous_v = 0.0;
  double peak_v = 0.0;
  while (world.translating()) {
    world.Step();
    const Pose2 pose = world.ground_truth_pose();
    const double v = std::hypot(pose.x_m - previous.x_m, pose.y_m - previous.y_m) / dt;
    EXPECT_LE(v, kTranslateVelocity_mps * (1.0 + kLimitSlack));
    EXPECT_LE(std::abs(v - previous_v), kTranslateAcceleration_mps2 * dt * (1.0 + kLimitSlack));
    peak_v = std::max(peak_v, v);
    previous_v = v;
    previous = pose;
  }
  EXPECT_NEAR(peak_v, kTranslateVelocity_mps, kLimitSlack);
  EXPECT_LE(previous_v, kTranslateAcceleration_mps2 * dt * (1.0 + kLimitSlack));

  world.RotateRelative(-2.0);
  double previous_w = 0.0;
  double peak_w = 0.0;
  while (world.rotating()) {
    const double yaw_before = world.ground_truth_pose().yaw_rad;
    world.Step();
    const double w = std::abs(AngleDiff(world.ground_truth_pose().yaw_rad, yaw_before)) / dt;
    EXPECT_LE(w, kRotateVelocity_radps * (1.0 + kLimitSlack));
    EXPECT_LE(std::abs(w - previous_w), kRotateAcceleration_radps2 * dt * (1.0 + kLimitSlack));
    peak_w = std::max(peak_w, w);
    previous_w = w;
  }
  EXPECT_NEAR(peak_w, kRotateVelocity_radps, kLimitSlack);
}

TEST(World, LimitsAreClampedToTheRobotMaximum) {
  World world(test::OpenFloorScene());
  const DriveLimits max;
  world.SetTranslateVelocity(10.0);
  world.SetTranslateAcceleration(10.0);
  world.SetRotateVelocity(-1.0);
  world.SetRotateAcceleration(0.0);  // ignored
  EXPECT_EQ(world.translate_velocity_limit_mps(), max.max_translate_velocity_mps);
  EXPECT_EQ(world.translate_acceleration_limit_mps2(), max.translate_acceleration_mps2);
  EXPECT_EQ(world.rotate_velocity_limit_radps(), 0.0);
  EXPECT_EQ(world.rotate_acceleration_limit_radps2(), max.rotate_acceleration_radps2);
  world.RunTranslate(-5.0);
  StepFor(world, 3.0);
  EXPECT_EQ(world.translate_velocity_mps(), -max.max_translate_velocity_mps);
}

TEST(World, VelocityModeRunsUntilHalted) {
  World world(test::OpenFloorScene());
  constexpr double kVelocity_mps = -0.3;
  constexpr double kDuration_s = 2.0;
  const double a = DriveLimits{}.translate_acceleration_mps2;
  world.RunTranslate(kVelocity_mps);
  StepFor(world, kDuration_s);
  EXPECT_EQ(world.translate_velocity_mps(), kVelocity_mps);
  // x(t) = v·t − v·|v|/(2a) after the ramp; the discrete ramp differs by under one step.
  const double expected_x =
      kVelocity_mps * kDuration_s - kVelocity_mps * std::abs(kVelocity_mps) / (2.0 * a);
  EXPECT_NEAR(world.ground_truth_pose().x_m, expected_x, std::abs(kVelocity_mps) * world.step_s());
  EXPECT_EQ(world.RunUntilIdle(1.0).outcome, RunOutcome::kTimeout);
  EXPECT_TRUE(world.translating());

  constexpr double kSpin_radps = 1.0;
  world.RunRotate(kSpin_radps);
  StepFor(world, 1.0);
  EXPECT_EQ(world.rotate_velocity_radps(), kSpin_radps);
  world.Halt();
  EXPECT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
  EXPECT_TRUE(world.idle());
}

TEST(World, HaltStopsWithinTheDecelerationDistance) {
  World world(test::OpenFloorScene());
  const DriveLimits limits;
  const double v = limits.max_translate_velocity_mps;
  const double a = limits.translate_acceleration_mps2;
  world.RunTranslate(v);
  StepFor(world, 2.0 * v / a);
  ASSERT_EQ(world.translate_velocity_mps(), v);
  const double halted_at_x = world.ground_truth_pose().x_m;
  world.HaltTranslate();
  ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
  const double stop_distance_m = world.ground_truth_pose().x_m - halted_at_x;
  const double braking_distance_m = v * v / (2.0 * a);
  EXPECT_LE(stop_distance_m, braking_distance_m);
  EXPECT_GE(stop_distance_m, braking_distance_m - v * world.step_s());
}

TEST(World, RunUntilIdleReturnsAtOnceWhenIdle) {
  World world(test::OpenFloorScene());
  const RunResult result = world.RunUntilIdle(kLongTimeout_s);
  EXPECT_EQ(result.outcome, RunOutcome::kDone);
  EXPECT_EQ(result.time_s, 0.0);
}

/// Penetration of the robot (axis at pose, radius r) into the face x_O = −half_x of a box.
double PenetrationIntoBoxFace(const Pose2& pose, double radius_m, const ObstacleSpec& box) {
  const Eigen::Vector2d d_W = Eigen::Vector2d(pose.x_m, pose.y_m) - box.position_W;
  const Eigen::Vector2d d_O = Eigen::Rotation2Dd(-box.yaw_rad) * d_W;
  const double axis_to_face_m = -d_O.x() - box.size_m.x() / 2.0;
  return radius_m - axis_to_face_m;
}

class BumpSwitchTest : public ::testing::TestWithParam<int> {};

TEST_P(BumpSwitchTest, DrivingIntoABoxStopsOnTheSwitchFacingIt) {
  const int expected_switch = GetParam();
  constexpr double kStartYaw_rad = 0.4;  // the skirt keeps this yaw
  constexpr double kFaceDistance_m = 0.6;
  const Eigen::Vector3d box_size_m(0.3, 0.8, 0.4);
  const double bearing_S_rad = expected_switch * 60.0 * kDegToRad;
  const double bearing_W_rad = kStartYaw_rad + bearing_S_rad;
  const Eigen::Vector2d direction_W(std::cos(bearing_W_rad), std::sin(bearing_W_rad));
  Scene scene = test::OpenFloorScene({0.0, 0.0, kStartYaw_rad});
  scene.obstacles.push_back(test::Box(1, direction_W * (kFaceDistance_m + box_size_m.x() / 2.0),
                                      bearing_W_rad, box_size_m));
  World world(scene);

  world.RotateRelative(std::remainder(bearing_S_rad, 2.0 * kPi));
  ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
  world.TranslateRelative(2.0);
  const RunResult result = world.RunUntilIdle(kLongTimeout_s);
  ASSERT_EQ(result.outcome, RunOutcome::kBumped);
  ASSERT_TRUE(result.bump.has_value());
  EXPECT_EQ(result.bump->switch_index, expected_switch);
  EXPECT_EQ(result.bump->switch_name, kBumpSwitchNames[static_cast<std::size_t>(expected_switch)]);
  EXPECT_EQ(result.bump->time_s, world.time_s());
  EXPECT_EQ(world.bump_mask(), 1u << expected_switch);
  EXPECT_TRUE(world.idle());
  EXPECT_EQ(world.collision_count(), 1);
  ASSERT_EQ(world.bump_events().size(), 1u);

  const Pose2 pose = world.ground_truth_pose();
  const double penetration_m =
      PenetrationIntoBoxFace(pose, scene.robot.radius_m, scene.obstacles[0]);
  RecordProperty("penetration_um", static_cast<int>(std::lround(penetration_m * 1e6)));
  EXPECT_LE(penetration_m, kMaxPenetration_m);
  EXPECT_GE(penetration_m, -kMaxBumpGap_m);
  const Eigen::Vector2d contact_W = result.bump->contact_point_W.head<2>();
  EXPECT_NEAR(contact_W.dot(direction_W), kFaceDistance_m, kContactPointOnFace_m);

  // Halted: it stays where it stopped.
  StepFor(world, 0.5);
  EXPECT_EQ(world.ground_truth_pose().x_m, pose.x_m);
  EXPECT_EQ(world.ground_truth_pose().y_m, pose.y_m);
}

INSTANTIATE_TEST_SUITE_P(AllSixSwitches, BumpSwitchTest, ::testing::Range(0, kBumpSwitchCount),
                         [](const ::testing::TestParamInfo<int>& param_info) {
                           return std::string(
                               kBumpSwitchNames[static_cast<std::size_t>(param_info.param)]);
                         });

TEST(World, RoundObstaclesStopTheRobotAtTheirSurface) {
  constexpr double kRound_m = 0.12;
  constexpr double kCentreDistance_m = 0.9;
  const std::vector<ObstacleSpec> round = {
      test::Cylinder(1, {kCentreDistance_m, 0.0}, 0.0, kRound_m, 0.5, false),
      test::Cylinder(1, {kCentreDistance_m, 0.0}, 0.5 * kPi, kRound_m, 0.8, true),
      test::Sphere(1, {kCentreDistance_m, 0.0}, kRound_m)};
  for (const ObstacleSpec& obstacle : round) {
    Scene scene = test::OpenFloorScene();
    scene.obstacles.push_back(obstacle);
    World world(scene);
    world.TranslateRelative(2.0);
    const RunResult result = world.RunUntilIdle(kLongTimeout_s);
    ASSERT_EQ(result.outcome, RunOutcome::kBumped) << obstacle.name;
    EXPECT_EQ(result.bump->switch_name, "front") << obstacle.name;
    // Side against side: the axes are r_robot + r apart at contact.
    const double penetration_m =
        scene.robot.radius_m + kRound_m - (kCentreDistance_m - world.ground_truth_pose().x_m);
    EXPECT_LE(penetration_m, kMaxPenetration_m) << obstacle.name;
    EXPECT_GE(penetration_m, -kMaxBumpGap_m) << obstacle.name;
  }
}

TEST(World, BumpIsEdgeTriggeredAndEachTouchCounts) {
  Scene scene = test::OpenFloorScene();
  scene.obstacles.push_back(test::Box(1, {0.8, 0.0}, 0.0, {0.2, 1.0, 0.5}));
  World world(scene);
  world.TranslateRelative(1.0);
  ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kBumped);
  world.TranslateRelative(-0.1);
  EXPECT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
  EXPECT_EQ(world.bump_mask(), 0);
  world.TranslateRelative(0.5);
  const RunResult again = world.RunUntilIdle(kLongTimeout_s);
  ASSERT_EQ(again.outcome, RunOutcome::kBumped);
  EXPECT_EQ(again.bump->switch_name, "front");
  EXPECT_EQ(world.collision_count(), 2);
  EXPECT_EQ(world.bump_events().size(), 2u);
}

TEST(World, WallsStopTheRobotAtTheRoomEdge) {
  Scene scene = test::OpenFloorScene({0.0, 0.0, 0.5 * kPi});
  scene.room.size_x_m = 7.0;
  scene.room.size_y_m = 5.0;
  scene.room.walls = WallSpec{};
  World world(scene);
  world.TranslateRelative(5.0);  // towards the wall whose outer face is y = +2.5
  const RunResult result = world.RunUntilIdle(kLongTimeout_s);
  ASSERT_EQ(result.outcome, RunOutcome::kBumped);
  EXPECT_EQ(result.bump->switch_name, "front");
  // Walls stand inside the room: the inner face is one thickness in from the edge.
  const double inner_face_y_m = scene.room.size_y_m / 2.0 - scene.room.walls->thickness_m;
  const double penetration_m =
      scene.robot.radius_m - (inner_face_y_m - world.ground_truth_pose().y_m);
  EXPECT_LE(penetration_m, kMaxPenetration_m);
  EXPECT_GE(penetration_m, -kMaxBumpGap_m);
}

TEST(World, ObstaclePosesRestOnTheFloorAndOnlyDynamicOnesMoveWhenPushed) {
  Scene scene = test::OpenFloorScene();
  constexpr double kPushedMass_kg = 2.0;
  const Eigen::Vector3d box_size_m(0.3, 0.3, 0.3);
  scene.obstacles.push_back(test::Box(1, {0.6, 0.0}, 0.0, box_size_m, kPushedMass_kg));
  scene.obstacles.push_back(test::Cylinder(2, {-1.0, 1.0}, 0.5 * kPi, 0.1, 0.6, true));
  scene.obstacles.push_back(test::Sphere(3, {-1.0, -1.0}, 0.2));
  World world(scene);
  const std::vector<Eigen::Isometry3d> at_rest = world.obstacle_poses_W();
  ASSERT_EQ(at_rest.size(), 3u);
  EXPECT_TRUE(at_rest[0].translation().isApprox(Eigen::Vector3d(0.6, 0.0, 0.15)));
  EXPECT_TRUE(at_rest[1].translation().isApprox(Eigen::Vector3d(-1.0, 1.0, 0.1)));
  // Lying cylinder: its axis (x_O) turned by the yaw, here onto y_W.
  EXPECT_TRUE((at_rest[1].linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_TRUE(at_rest[2].translation().isApprox(Eigen::Vector3d(-1.0, -1.0, 0.2)));

  world.TranslateRelative(1.0);
  ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kBumped);
  // The front switch stays closed (switches are edge-triggered): driving on pushes the box.
  constexpr double kPush_m = 0.3;
  world.TranslateRelative(kPush_m);
  const RunResult pushed = world.RunUntilIdle(kLongTimeout_s);
  StepFor(world, 1.0);
  const std::vector<Eigen::Isometry3d> after = world.obstacle_poses_W();
  constexpr double kMinPush_m = 0.5 * kPush_m;
  EXPECT_GT(after[0].translation().x() - at_rest[0].translation().x(), kMinPush_m)
      << "push outcome " << static_cast<int>(pushed.outcome);
  EXPECT_TRUE(after[1].isApprox(at_rest[1]));
  EXPECT_TRUE(after[2].isApprox(at_rest[2]));
}

TEST(World, ZeroNoiseOdometryEqualsGroundTruth) {
  World world(test::OpenFloorScene({0.2, 0.1, 0.3}));
  world.TranslateRelative(1.0);
  world.RotateRelative(90.0 * kDegToRad);  // at the same time: an arc
  ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
  world.TranslateRelative(-0.4);
  ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
  const Pose2 truth = world.ground_truth_pose();
  const Pose2 odometry = world.odometry_pose();
  EXPECT_NEAR(odometry.x_m, truth.x_m, kOdometryMatchesTruth_m);
  EXPECT_NEAR(odometry.y_m, truth.y_m, kOdometryMatchesTruth_m);
  EXPECT_NEAR(AngleDiff(odometry.yaw_rad, truth.yaw_rad), 0.0, kOdometryMatchesTruth_rad);
  EXPECT_NEAR(world.translate_counter_m(), 0.6, kOdometryMatchesTruth_m);
  EXPECT_NEAR(world.rotate_counter_rad(), 90.0 * kDegToRad, kOdometryMatchesTruth_rad);
}

TEST(World, OdometryNoiseIsARandomWalkOfTheConfiguredSize) {
  constexpr int kRuns = 200;
  constexpr double kSigmaTranslate_m = 0.02;  // per √m
  constexpr double kSigmaRotate_rad = 0.01;   // per √rad
  constexpr double kDistance_m = 1.0;
  constexpr double kAngle_rad = 90.0 * kDegToRad;
  // The sample std of N normal values has a relative std of 1/√(2N) = 5 % at N = 200: ±20 %
  // is four of those. The sample mean has std σ/√N: allow four of those.
  constexpr double kStdRelativeTolerance = 0.20;
  constexpr double kMeanToleranceInStandardErrors = 4.0;
  const double expected_translate_std_m = kSigmaTranslate_m * std::sqrt(kDistance_m);
  const double expected_heading_std_rad = kSigmaRotate_rad * std::sqrt(kAngle_rad);

  double sum_x = 0.0, sum_xx = 0.0, sum_yaw = 0.0, sum_yawyaw = 0.0;
  for (int run = 0; run < kRuns; ++run) {
    Scene scene = test::OpenFloorScene();
    scene.noise.seed = 1000 + static_cast<std::uint64_t>(run);
    scene.noise.odometry.translation_sigma_m = kSigmaTranslate_m;
    scene.noise.odometry.rotation_sigma_rad = kSigmaRotate_rad;
    World world(scene);
    world.TranslateRelative(kDistance_m);
    ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
    world.RotateRelative(kAngle_rad);
    ASSERT_EQ(world.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
    // Heading noise only accrues during the rotation, after the translation: the position error
    // is all along x.
    const double error_x = world.odometry_pose().x_m - world.ground_truth_pose().x_m;
    const double error_yaw =
        AngleDiff(world.odometry_pose().yaw_rad, world.ground_truth_pose().yaw_rad);
    sum_x += error_x;
    sum_xx += error_x * error_x;
    sum_yaw += error_yaw;
    sum_yawyaw += error_yaw * error_yaw;
  }
  const double mean_x = sum_x / kRuns;
  const double mean_yaw = sum_yaw / kRuns;
  const double std_x = std::sqrt((sum_xx - kRuns * mean_x * mean_x) / (kRuns - 1));
  const double std_yaw = std::sqrt((sum_yawyaw - kRuns * mean_yaw * mean_yaw) / (kRuns - 1));
  RecordProperty("translate_error_std_um", static_cast<int>(std::lround(std_x * 1e6)));
  RecordProperty("heading_error_std_urad", static_cast<int>(std::lround(std_yaw * 1e6)));
  EXPECT_NEAR(std_x, expected_translate_std_m, kStdRelativeTolerance * expected_translate_std_m);
  EXPECT_NEAR(std_yaw, expected_heading_std_rad, kStdRelativeTolerance * expected_heading_std_rad);
  EXPECT_NEAR(mean_x, 0.0,
              kMeanToleranceInStandardErrors * expected_translate_std_m / std::sqrt(kRuns));
  EXPECT_NEAR(mean_yaw, 0.0,
              kMeanToleranceInStandardErrors * expected_heading_std_rad / std::sqrt(kRuns));
}

struct Trajectory {
  std::vector<Pose2> truth;
  std::vector<Pose2> odometry;
  std::vector<Eigen::Vector3d> pushed_box_W;
};

Trajectory Drive(std::uint64_t seed) {
  Scene scene = test::OpenFloorScene({0.0, 0.0, 0.2});
  scene.noise.seed = seed;
  scene.noise.odometry.translation_sigma_m = 0.01;
  scene.noise.odometry.rotation_sigma_rad = 0.02;
  scene.obstacles.push_back(test::Box(1, {1.5, 0.6}, 0.3, {0.3, 0.3, 0.3}, 1.5));
  scene.obstacles.push_back(test::Sphere(2, {0.5, 1.2}, 0.15, 0.5));
  World world(scene);
  Trajectory trajectory;
  const auto record = [&] {
    trajectory.truth.push_back(world.ground_truth_pose());
    trajectory.odometry.push_back(world.odometry_pose());
    trajectory.pushed_box_W.push_back(world.obstacle_poses_W()[0].translation());
  };
  world.RotateRelative(0.25);
  world.TranslateRelative(2.5);  // into the dynamic box
  while (!world.idle() && world.time_s() < kLongTimeout_s) {
    world.Step();
    record();
  }
  world.RunRotate(0.7);
  world.RunTranslate(-0.2);
  for (int i = 0; i < 600; ++i) {
    world.Step();
    record();
  }
  return trajectory;
}

bool BitwiseEqual(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].x_m != b[i].x_m || a[i].y_m != b[i].y_m || a[i].yaw_rad != b[i].yaw_rad) {
      return false;
    }
  }
  return true;
}

TEST(World, SameSceneAndSeedGiveBitwiseIdenticalTrajectories) {
  const Trajectory first = Drive(7);
  const Trajectory second = Drive(7);
  const Trajectory other_seed = Drive(8);
  ASSERT_FALSE(first.truth.empty());
  EXPECT_TRUE(BitwiseEqual(first.truth, second.truth));
  EXPECT_TRUE(BitwiseEqual(first.odometry, second.odometry));
  EXPECT_EQ(first.pushed_box_W, second.pushed_box_W);
  // The noise is kept apart from the physics: another seed changes only the odometry.
  EXPECT_TRUE(BitwiseEqual(first.truth, other_seed.truth));
  EXPECT_FALSE(BitwiseEqual(first.odometry, other_seed.odometry));
}

TEST(World, InvalidInputNamesEveryBadField) {
  Scene scene = test::OpenFloorScene();
  scene.robot.radius_m = -0.17;
  scene.obstacles.push_back(test::Sphere(1, {1.0, 0.0}, 0.0));
  WorldOptions options;
  options.step_s = 0.0;
  try {
    World world(scene, options);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("robot.radius_m"), std::string::npos) << message;
    EXPECT_NE(message.find("-0.17"), std::string::npos) << message;
    EXPECT_NE(message.find("obstacles[0].radius_m"), std::string::npos) << message;
    EXPECT_NE(message.find("options.step_s"), std::string::npos) << message;
  }
}

TEST(World, IsMovable) {
  World first(test::OpenFloorScene());
  first.TranslateRelative(0.1);
  World second(std::move(first));
  EXPECT_EQ(second.RunUntilIdle(kLongTimeout_s).outcome, RunOutcome::kDone);
  EXPECT_NEAR(second.ground_truth_pose().x_m, 0.1, kExactPose_m);
}

}  // namespace
}  // namespace fbn::sim
