// PoseEstimate: the odometry corrected by measured increments, weighted by their stated noise.
#include <cmath>

#include <gtest/gtest.h>

#include "robot/navigator/pose_estimate.h"
#include "sim/camera_mount.h"

namespace fbn::robot {
namespace {

/// Poses composed and inverted in double precision agree to this, metres or radians.
constexpr double kExact = 1e-9;
constexpr double kVisualSigma_m = 0.005;
constexpr double kVisualSigma_rad = 0.003;

nav::Pose2 Odometry(double x, double y, double yaw) { return {x, y, yaw}; }

PoseCorrectionOptions Enabled() {
  PoseCorrectionOptions options;
  options.enabled = true;
  return options;
}

TEST(PoseEstimate, AMeasurementThatAgreesWithTheOdometryChangesNothing) {
  PoseEstimate estimate{Enabled()};
  const nav::Pose2 start = Odometry(1.0, 2.0, 0.3);
  estimate.Begin(start);
  const nav::Pose2 end = Odometry(1.0 - 0.05 * std::sin(0.3), 2.0 + 0.05 * std::cos(0.3), 0.3);
  estimate.Travelled(start, Odometry(start.x_m, start.y_m, 0.3 + M_PI / 2));
  estimate.Travelled(Odometry(start.x_m, start.y_m, 0.3 + M_PI / 2),
                     Odometry(end.x_m, end.y_m, 0.3 + M_PI / 2));
  estimate.Travelled(Odometry(end.x_m, end.y_m, 0.3 + M_PI / 2), end);
  EXPECT_EQ(
      estimate.FuseIncrement(end, nav::PoseInFrame(start, end), kVisualSigma_m, kVisualSigma_rad),
      FusionResult::kFused);
  const nav::Pose2 corrected = estimate.Corrected(end);
  EXPECT_NEAR(corrected.x_m, end.x_m, kExact);
  EXPECT_NEAR(corrected.y_m, end.y_m, kExact);
  EXPECT_NEAR(corrected.yaw_rad, end.yaw_rad, kExact);
}

TEST(PoseEstimate, AHeadingErrorOfTheTurnsIsTakenOutAndLaterMotionFollowsTheCorrectedHeading) {
  const PoseCorrectionOptions options = Enabled();
  PoseEstimate estimate{options};
  const nav::Pose2 start = Odometry(0, 0, 0);
  estimate.Begin(start);
  // Two quarter turns that came back 0.05 rad short by the odometry; the views say no turn.
  const nav::Pose2 end = Odometry(0, 0, 0.05);
  estimate.Travelled(start, Odometry(0, 0, M_PI / 2));
  estimate.Travelled(Odometry(0, 0, M_PI / 2), end);
  ASSERT_EQ(estimate.FuseIncrement(end, Odometry(0, 0, 0), kVisualSigma_m, kVisualSigma_rad),
            FusionResult::kFused);
  // The weight of the odometry: σ_v² / (σ_o² + σ_v²), σ_o² = σ_r²·π.
  const double var_o = options.odometry_rotation_sigma_rad * options.odometry_rotation_sigma_rad *
                       (M_PI / 2 + std::abs(0.05 - M_PI / 2));
  const double var_v = kVisualSigma_rad * kVisualSigma_rad;
  EXPECT_NEAR(estimate.Corrected(end).yaw_rad, 0.05 * var_v / (var_o + var_v), kExact);
  // One metre more by the odometry, straight along its (wrong) heading of 0.05 rad.
  const nav::Pose2 later = Odometry(std::cos(0.05), std::sin(0.05), 0.05);
  const nav::Pose2 corrected = estimate.Corrected(later);
  const double yaw = estimate.Corrected(end).yaw_rad;
  EXPECT_NEAR(corrected.x_m, std::cos(yaw), kExact);
  EXPECT_NEAR(corrected.y_m, std::sin(yaw), kExact);
}

TEST(PoseEstimate, AMeasurementOutsideTheGateIsRejected) {
  PoseEstimate estimate{Enabled()};
  const nav::Pose2 start = Odometry(0, 0, 0), end = Odometry(0.5, 0, 0);
  estimate.Begin(start);
  estimate.Travelled(start, end);
  EXPECT_EQ(estimate.FuseIncrement(end, Odometry(0.5, 0, 1.0), kVisualSigma_m, kVisualSigma_rad),
            FusionResult::kRejected);
  EXPECT_EQ(estimate.FuseIncrement(end, Odometry(1.5, 0, 0), kVisualSigma_m, kVisualSigma_rad),
            FusionResult::kRejected);
  EXPECT_NEAR(estimate.Corrected(end).x_m, 0.5, kExact);
  EXPECT_NEAR(estimate.Corrected(end).yaw_rad, 0.0, kExact);
}

TEST(PoseEstimate, DisabledItIsTheOdometry) {
  PoseCorrectionOptions options;
  options.enabled = false;
  PoseEstimate estimate{options};
  const nav::Pose2 end = Odometry(0, 0, 0.05);
  estimate.Begin(Odometry(0, 0, 0));
  estimate.Travelled(Odometry(0, 0, 0), end);
  EXPECT_EQ(estimate.FuseIncrement(end, Odometry(0, 0, 0), kVisualSigma_m, kVisualSigma_rad),
            FusionResult::kDisabled);
  EXPECT_NEAR(estimate.Corrected(end).yaw_rad, 0.05, kExact);
}

TEST(PoseEstimate, TheCamerasMotionGivesTheRobotsMotion) {
  const Eigen::Isometry3d X_BC = sim::CameraInRobot(sim::CameraMountSpec{});
  const nav::Pose2 a = Odometry(0.3, -0.2, 0.4), b = Odometry(1.1, 0.5, -0.7);
  const Eigen::Isometry3d X_C2C1 =
      (nav::RobotInWorld(b) * X_BC).inverse() * nav::RobotInWorld(a) * X_BC;
  const nav::Pose2 motion = RobotMotionOfCamera(X_C2C1, X_BC);
  const nav::Pose2 expected = nav::PoseInFrame(a, b);
  EXPECT_NEAR(motion.x_m, expected.x_m, kExact);
  EXPECT_NEAR(motion.y_m, expected.y_m, kExact);
  EXPECT_NEAR(motion.yaw_rad, expected.yaw_rad, kExact);
}

TEST(PoseEstimate, BadOptionsAreNamed) {
  PoseCorrectionOptions options;
  options.odometry_rotation_sigma_rad = 0.0;
  options.gate_sigmas = -1.0;
  EXPECT_NE(options.Problems().find("odometry_rotation_sigma_rad"), std::string::npos);
  EXPECT_NE(options.Problems().find("gate_sigmas"), std::string::npos);
  EXPECT_THROW(PoseEstimate{options}, std::invalid_argument);
}

}  // namespace
}  // namespace fbn::robot
