// The navigator's policy on a fake HAL (tests/robot/navigator/fake_hal.h): an exact robot, a
// camera that sees a flat textured floor, invisible posts that only a bump finds. No scene is
// rendered and no physics runs.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "robot/navigator/navigator.h"
#include "sim/camera_mount.h"
#include "tests/robot/navigator/fake_hal.h"

namespace fbn::robot {
namespace {

using test::FakeMotion;
using test::FakeRobot;
using test::FloorCamera;
using test::InvisiblePost;

constexpr double kRobotRadius_m = 0.17;

/// The floor textures the policy is tested on.
class NavigatorPolicy : public ::testing::TestWithParam<std::uint64_t> {};

struct Rig {
  explicit Rig(std::uint64_t texture_seed, std::vector<InvisiblePost> posts = {})
      : robot(kRobotRadius_m, std::move(posts)),
        camera(robot, nav::PinholeCamera::Wat902a(), sim::CameraInRobot(sim::CameraMountSpec{}),
               texture_seed) {}
  NavigationResult Run(const Eigen::Vector2d& goal_W, const NavigatorOptions& options) {
    Navigator navigator(camera, robot, {sim::CameraInRobot(sim::CameraMountSpec{}), kRobotRadius_m},
                        options);
    return navigator.Run(goal_W, [&](const CycleRecord& r) { records.push_back(r); });
  }
  double DistanceTo(const Eigen::Vector2d& p_W) const {
    return (Eigen::Vector2d(robot.pose_W().x_m, robot.pose_W().y_m) - p_W).norm();
  }
  FakeRobot robot;
  FloorCamera camera;
  std::vector<CycleRecord> records;
};

TEST_P(NavigatorPolicy, OnAnOpenFloorItDrivesToTheGoal) {
  Rig rig(GetParam());
  const Eigen::Vector2d goal_W(2.0, 0.5);
  const NavigatorOptions options;
  const NavigationResult result = rig.Run(goal_W, options);
  EXPECT_EQ(result.outcome, NavigationOutcome::kGoalReached) << ToString(result.outcome);
  EXPECT_LE(rig.DistanceTo(goal_W), options.goal_radius_m);
  EXPECT_EQ(result.bumps, 0);
  EXPECT_LE(result.cycles, 4);
}

/// One bump on `post`, each bump followed by a back-off of retreat_m, no push into the post, and
/// the goal beyond it reached.
void ExpectOneBumpAndTheGoal(std::uint64_t texture_seed, const InvisiblePost& post) {
  Rig rig(texture_seed, {post});
  const Eigen::Vector2d goal_W(2.6, 0.0);
  const NavigatorOptions options;
  const NavigationResult result = rig.Run(goal_W, options);
  ASSERT_GE(rig.robot.bumps(), 1) << "the leg must meet the post";
  EXPECT_EQ(result.bumps, rig.robot.bumps());
  // The motion after the bump backs off retreat_m along the way the robot came.
  const std::vector<FakeMotion>& motions = rig.robot.motions();
  for (std::size_t i = 0; i + 1 < motions.size(); ++i) {
    if (!motions[i].bumped) continue;
    EXPECT_EQ(motions[i + 1].kind, FakeMotion::Kind::kTranslate);
    EXPECT_DOUBLE_EQ(motions[i + 1].amount, -options.retreat_m);
  }
  EXPECT_EQ(rig.robot.pushes(), 0) << "it pushed into the post it had bumped";
  EXPECT_EQ(rig.robot.bumps(), 1) << "it met the remembered contact again";
  EXPECT_EQ(result.outcome, NavigationOutcome::kGoalReached) << ToString(result.outcome);
  EXPECT_LE(rig.DistanceTo(goal_W), options.goal_radius_m);
}

// A bump mid-leg: the robot backs off retreat_m, remembers the contact over the closed switch's
// sector, and the next plans go round it: one bump, no push into the post, the goal reached.
TEST_P(NavigatorPolicy, ABumpMidLegBacksOffAndThePlanGoesRoundTheContact) {
  // A glass post on the straight line to the goal, or beside it so that the contact lies off
  // the switch's centre: the camera sees open floor all the way.
  for (const double offset_m : {0.0, 0.12}) {
    SCOPED_TRACE("post offset " + std::to_string(offset_m) + " m");
    ExpectOneBumpAndTheGoal(GetParam(), {{1.2, offset_m}, 0.05});
  }
}

TEST_P(NavigatorPolicy, AStaleSecondViewEndsTheRunWithAFaultAndTheRobotHalted) {
  Rig rig(GetParam());
  rig.camera.StaleFrom(2);
  NavigatorOptions options;
  options.max_cycles = 3;
  const NavigationResult result = rig.Run({2.0, 0.0}, options);
  EXPECT_EQ(result.outcome, NavigationOutcome::kFault);
  EXPECT_NE(result.status.message.find("no fresh frame"), std::string::npos)
      << result.status.message;
  EXPECT_EQ(rig.camera.grabs(), 1 + options.fresh_frame_grabs);
  EXPECT_GE(rig.robot.halts(), 1);
  EXPECT_GE(result.halt_latency_s, 0.0);
}

INSTANTIATE_TEST_SUITE_P(TextureSeeds, NavigatorPolicy, ::testing::Values(1u, 7u, 19u, 42u));

}  // namespace
}  // namespace fbn::robot
