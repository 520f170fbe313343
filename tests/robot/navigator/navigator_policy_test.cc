// The navigator's policy on a fake HAL (tests/robot/navigator/fake_hal.h): an exact robot, a
// camera that sees a flat textured floor, invisible posts that only a bump finds. No scene is
// rendered and no physics runs.
#include <algorithm>
#include <cmath>
#include <cstdio>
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

/// Where each bump met `post`: the point of its surface toward the robot's centre.
std::vector<Eigen::Vector2d> TouchPoints(const std::vector<FakeMotion>& motions,
                                         const InvisiblePost& post) {
  std::vector<Eigen::Vector2d> points;
  for (const FakeMotion& m : motions) {
    if (!m.bumped) continue;
    const Eigen::Vector2d centre(m.after_W.x_m, m.after_W.y_m);
    points.push_back(post.centre_W + post.radius_m * (centre - post.centre_W).normalized());
  }
  return points;
}

/// Two bumps on one post touch it this far apart at least: a contact, once met, is kept clear of.
constexpr double kNewTouch_m = 0.05;

// The aim inside an obstacle: the goal is the centre of a glass post, so no pose within the goal
// radius exists. The robot meets the post, backs off, keeps the contact and never drives into it
// again; it never claims the goal.
TEST_P(NavigatorPolicy, AGoalInsideAnObstacleIsNeverClaimedNorPushedInto) {
  const InvisiblePost post{{2.0, 0.0}, 0.15};
  Rig rig(GetParam(), {post});
  NavigatorOptions options;
  options.max_cycles = 12;
  const NavigationResult result = rig.Run(post.centre_W, options);
  std::printf("goal in a post: %s after %d cycles, %d bumps, %d pushes, %.3f m from the post\n",
              ToString(result.outcome), result.cycles, rig.robot.bumps(), rig.robot.pushes(),
              rig.DistanceTo(post.centre_W));
  EXPECT_NE(result.outcome, NavigationOutcome::kGoalReached);
  EXPECT_NE(result.outcome, NavigationOutcome::kFault) << result.status.message;
  EXPECT_GE(rig.robot.bumps(), 1) << "the way to the goal must meet the post";
  EXPECT_EQ(rig.robot.pushes(), 0) << "it pushed into the post it had bumped";
  const std::vector<Eigen::Vector2d> touched = TouchPoints(rig.robot.motions(), post);
  for (std::size_t i = 0; i < touched.size(); ++i) {
    std::printf("  touch %zu at (%.3f, %.3f)\n", i, touched[i].x(), touched[i].y());
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GE((touched[i] - touched[j]).norm(), kNewTouch_m)
          << "bump " << i << " touched the post where bump " << j << " did";
    }
  }
}

// An enclosed goal: a pen of glass posts round it, the gaps narrower than the robot. The robot
// meets the pen, never pushes into a post it has met, and never claims the goal.
TEST_P(NavigatorPolicy, AGoalInAPenOfGlassPostsIsNeverClaimedNorPushedInto) {
  const Eigen::Vector2d goal_W(2.2, 0.0);
  std::vector<InvisiblePost> pen;
  constexpr double kPenRadius_m = 0.6, kPostRadius_m = 0.08;
  for (int i = 0; i < 12; ++i) {  // 0.31 m between centres: 0.15 m gaps for a 0.34 m robot
    const double a = 2.0 * M_PI * i / 12;
    pen.push_back(
        {goal_W + kPenRadius_m * Eigen::Vector2d(std::cos(a), std::sin(a)), kPostRadius_m});
  }
  Rig rig(GetParam(), pen);
  NavigatorOptions options;
  options.max_cycles = 16;
  const NavigationResult result = rig.Run(goal_W, options);
  std::printf("goal in a pen: %s after %d cycles, %d bumps, %d pushes, %.3f m from the goal\n",
              ToString(result.outcome), result.cycles, rig.robot.bumps(), rig.robot.pushes(),
              rig.DistanceTo(goal_W));
  EXPECT_NE(result.outcome, NavigationOutcome::kGoalReached);
  EXPECT_NE(result.outcome, NavigationOutcome::kFault) << result.status.message;
  EXPECT_GE(rig.robot.bumps(), 1) << "the way to the goal must meet the pen";
  EXPECT_EQ(rig.robot.pushes(), 0) << "it pushed into a post it had bumped";
  EXPECT_GT(rig.DistanceTo(goal_W), kPenRadius_m - kPostRadius_m) << "it got into the pen";
}

// A dim floor (grey 28…36 under noise of σ = 2, the generated dim rooms' floor): no view is
// usable, so the search's full circle ends kViewsUnusable, never kNoPath.
TEST_P(NavigatorPolicy, ADimFloorEndsWithViewsUnusableNotNoPath) {
  FakeRobot robot(kRobotRadius_m);
  const Eigen::Isometry3d X_BC = sim::CameraInRobot(sim::CameraMountSpec{});
  FloorCamera camera(robot, nav::PinholeCamera::Wat902a(), X_BC, GetParam(), 2.0, 28.0, 36.0);
  const NavigatorOptions options;
  Navigator navigator(camera, robot, {X_BC, kRobotRadius_m}, options);
  std::vector<CycleRecord> records;
  const NavigationResult result =
      navigator.Run({2.0, 0.5}, [&](const CycleRecord& r) { records.push_back(r); });
  ASSERT_FALSE(records.empty());
  double most = 0.0;
  for (const CycleRecord& r : records) {
    if (r.view_quality) most = std::max(most, r.view_quality->contrast_ratio);
  }
  std::printf("dim floor: %s after %d cycles, contrast ratio at most %.2f\n",
              ToString(result.outcome), result.cycles, most);
  EXPECT_EQ(result.outcome, NavigationOutcome::kViewsUnusable) << ToString(result.outcome);
  EXPECT_EQ(records.back().kind, CycleKind::kViewsUnusable);
  EXPECT_LT(most, options.min_view_contrast_ratio);
  EXPECT_EQ(robot.bumps(), 0);
}

// The same floor in full contrast: every view is usable (the measure's other side).
TEST_P(NavigatorPolicy, EveryViewOfATexturedFloorIsUsable) {
  Rig rig(GetParam());
  const NavigatorOptions options;
  rig.Run({2.0, 0.5}, options);
  for (const CycleRecord& r : rig.records) {
    if (!r.view_quality) continue;
    EXPECT_GE(r.view_quality->contrast_ratio, options.min_view_contrast_ratio) << r.index;
  }
}

INSTANTIATE_TEST_SUITE_P(TextureSeeds, NavigatorPolicy, ::testing::Values(1u, 7u, 19u, 42u));

}  // namespace
}  // namespace fbn::robot
