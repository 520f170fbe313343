// The simulator behind the HAL: the same motions give the same poses as the World driven
// directly, bumps arrive as typed results, frames are the renderer's.
#include "robot/sim_backend/sim_backend.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "robot/eval/artifacts.h"
#include "robot/hal/drive.h"
#include "sim/camera_mount.h"
#include "sim/motion_script.h"

namespace fbn::robot {
namespace {

constexpr double kCommandedPose_m = 1e-3;                             // the bound: 1 mm
constexpr double kCommandedYaw_rad = 0.1 * std::numbers::pi / 180.0;  // and 0.1°
constexpr double kStepTolerance_s = 1e-9;

sim::Scene OpenFloor() {
  sim::Scene scene;
  scene.name = "hal_open_floor";
  scene.room.size_x_m = 8.0;
  scene.room.size_y_m = 8.0;
  scene.robot.start = {-1.0, 0.5, 0.3};
  scene.goal_W = {3.0, 0.0};
  scene.noise.odometry = {};
  return scene;
}

double AngleDiff(double a, double b) { return std::remainder(a - b, 2.0 * std::numbers::pi); }

TEST(SimBackend, ScriptThroughTheHalEndsOnTheCommandedPoseLikeTheWorldDirectly) {
  const sim::Scene scene = OpenFloor();
  const std::vector<sim::MotionStep> steps =
      sim::ParseMotionScript("translate 1.0; rotate 90deg; translate -0.25; rotate -30deg");
  SimBackend backend(scene);
  const std::vector<DriveStepResult> results = DriveScript(backend.robot(), steps);
  ASSERT_EQ(results.size(), steps.size());
  for (const DriveStepResult& r : results) EXPECT_EQ(r.result.outcome, MotionOutcome::kDone);

  sim::World direct(scene);
  sim::RunMotionScript(direct, steps);
  const nav::Pose2 hal = backend.world().ground_truth_pose();
  const nav::Pose2 ref = direct.ground_truth_pose();
  EXPECT_EQ(hal.x_m, ref.x_m);
  EXPECT_EQ(hal.y_m, ref.y_m);
  EXPECT_EQ(hal.yaw_rad, ref.yaw_rad);

  // Closed form of the commanded path.
  const sim::Pose2 s = scene.robot.start;
  const double yaw1 = s.yaw_rad + std::numbers::pi / 2.0;
  const double x = s.x_m + std::cos(s.yaw_rad) - 0.25 * std::cos(yaw1);
  const double y = s.y_m + std::sin(s.yaw_rad) - 0.25 * std::sin(yaw1);
  EXPECT_LE(std::hypot(hal.x_m - x, hal.y_m - y), kCommandedPose_m);
  EXPECT_LE(std::abs(AngleDiff(hal.yaw_rad, yaw1 - std::numbers::pi / 6.0)), kCommandedYaw_rad);
  // Zero odometry noise: odometry is the ground truth.
  EXPECT_NEAR(backend.robot().odometry_pose().x_m, hal.x_m, kCommandedPose_m);
  EXPECT_NEAR(backend.robot().odometry_pose().y_m, hal.y_m, kCommandedPose_m);
  EXPECT_FALSE(backend.robot().moving());
}

TEST(SimBackend, BumpArrivesAsATypedResultAndStopsTheScript) {
  sim::Scene scene = OpenFloor();
  scene.robot.start = {0.0, 0.0, 0.0};
  sim::ObstacleSpec box;
  box.id = 1;
  box.shape = sim::ShapeType::kBox;
  box.position_W = {1.0, 0.0};
  box.size_m = {0.3, 1.0, 0.4};
  scene.obstacles.push_back(box);
  SimBackend backend(scene);
  const std::vector<DriveStepResult> results =
      DriveScript(backend.robot(), sim::ParseMotionScript("translate 2.0; rotate 90deg"));
  ASSERT_EQ(results.size(), 1u) << "the script must stop at the bump";
  ASSERT_EQ(results[0].result.outcome, MotionOutcome::kBumped);
  ASSERT_TRUE(results[0].result.bump.has_value());
  EXPECT_EQ(results[0].result.bump->switch_name, "front");
  EXPECT_EQ(backend.robot().bump_mask(), 1u);
  // Stopped at the box face (x = 0.85) less the radius, within the 5 mm.
  EXPECT_NEAR(backend.world().ground_truth_pose().x_m, 0.85 - scene.robot.radius_m, 5e-3);
}

TEST(SimBackend, WaitAdvancesSimulatedTimeAndGrabRendersTheCurrentPose) {
  const sim::Scene scene = OpenFloor();
  SimBackend backend(scene);
  const double t0 = backend.world().time_s();
  EXPECT_EQ(backend.robot().Wait(0.5).outcome, MotionOutcome::kDone);
  EXPECT_NEAR(backend.world().time_s() - t0, 0.5, backend.world().step_s() + kStepTolerance_s);

  const GrabResult grab = backend.camera().Grab();
  ASSERT_TRUE(grab.status.ok());
  EXPECT_EQ(grab.frame.image.cols, backend.camera().model().width_px());
  EXPECT_EQ(grab.frame.image.rows, backend.camera().model().height_px());
  EXPECT_EQ(grab.frame.timestamp_s, backend.world().time_s());
  const Eigen::Isometry3d X_WC =
      sim::CameraInWorld(backend.world().ground_truth_pose(), scene.camera);
  EXPECT_TRUE(backend.last_frame().X_WC.isApprox(X_WC));
  // Successive grabs draw fresh sensor noise.
  const cv::Mat first = grab.frame.image.clone();
  const GrabResult again = backend.camera().Grab();
  EXPECT_GT(cv::norm(first, again.frame.image, cv::NORM_L1), 0.0);
}

}  // namespace
}  // namespace fbn::robot
