// The "100 ms delay on every message" fault: the camera and the robot of one simulator,
// served from one thread, reached through LinkDelayProxy. Everything still works — the motion
// ends where it ends driven directly, the frame after it is the backend's, the heartbeat holds —
// only slower, by the measured round trip.
#include <chrono>
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "robot/remote/camera_server.h"
#include "robot/remote/remote_camera.h"
#include "robot/remote/remote_robot.h"
#include "robot/remote/robot_server.h"
#include "robot/sim_backend/sim_backend.h"
#include "tests/robot/remote/link_delay_proxy.h"
#include "tests/robot/remote/link_test_support.h"

namespace fbn::robot::remote {
namespace {

constexpr auto kDelay = std::chrono::milliseconds(100);
constexpr double kDelay_s = 0.1;
constexpr double kLinkPose_m = 1e-12;  // as through a prompt link: the same physics steps
constexpr double kMotionTimeout_s = 30.0;

TEST(DelayedLink, EveryMessageHeld100MsAndTheCameraAndRobotStillWork) {
  const sim::Scene scene = OpenFloor();
  SimBackend served(scene);
  CameraServer camera_server(served.camera(), LoopbackAnyPort());
  RobotServer robot_server(served.robot(), LoopbackAnyPort());
  ServingThread serving({&camera_server, &robot_server});
  LinkDelayProxy camera_link(camera_server.endpoint(), kDelay);
  LinkDelayProxy robot_link(robot_server.endpoint(), kDelay);
  RemoteCamera camera(camera_link.endpoint());
  RemoteRobot robot(robot_link.endpoint());
  ASSERT_TRUE(camera.status().ok()) << camera.status().message;
  ASSERT_TRUE(robot.status().ok()) << robot.status().message;

  const auto start = std::chrono::steady_clock::now();
  ASSERT_TRUE(robot.SetTranslateVelocity(0.3).ok());
  const double round_trip_s = SecondsSince(start);
  std::cout << "delayed link: a command round trip took " << round_trip_s << " s (delay "
            << kDelay_s << " s each way)\n";
  EXPECT_GE(round_trip_s, 2.0 * kDelay_s) << "the proxy holds every message";

  SimBackend direct(scene);
  direct.robot().SetTranslateVelocity(0.3);
  ASSERT_TRUE(robot.TranslateRelative(0.5).ok());
  direct.robot().TranslateRelative(0.5);
  const MotionResult remote = robot.WaitUntilIdle(kMotionTimeout_s);
  ASSERT_EQ(remote.outcome, MotionOutcome::kDone) << remote.status.message;
  direct.robot().WaitUntilIdle(kMotionTimeout_s);
  EXPECT_NEAR(std::hypot(robot.odometry_pose().x_m - direct.robot().odometry_pose().x_m,
                         robot.odometry_pose().y_m - direct.robot().odometry_pose().y_m),
              0.0, kLinkPose_m);

  const GrabResult remote_frame = camera.Grab();
  const GrabResult local_frame = direct.camera().Grab();
  ASSERT_TRUE(remote_frame.status.ok()) << remote_frame.status.message;
  EXPECT_EQ(cv::norm(remote_frame.frame.image, local_frame.frame.image, cv::NORM_INF), 0.0)
      << "the frame after the motion, as the backend renders it";
  EXPECT_EQ(remote_frame.frame.timestamp_s, local_frame.frame.timestamp_s);
  EXPECT_GE(remote_frame.frame.timestamp_s, remote.end_time_s) << "captured after the motion";

  serving.Stop();
  EXPECT_EQ(robot_server.counters().heartbeat_halts, 0) << "the delayed heartbeat still holds";
  EXPECT_GT(camera_link.forwarded(), 0);
}

}  // namespace
}  // namespace fbn::robot::remote
