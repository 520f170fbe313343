// The robot link on loopback, serving the real simulator: motions through the link end where
// the same motions driven directly end, bumps and timeouts arrive as on the backend, a lost
// heartbeat halts the robot within the stated time, and every fault (nobody listening, a server
// that stops, another protocol version, garbage, a second client) is a typed error naming the
// endpoint — with no motion.
#include "robot/remote/remote_robot.h"

#include <chrono>
#include <cmath>
#include <iostream>
#include <mutex>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "robot/remote/robot_server.h"
#include "robot/sim_backend/sim_backend.h"
#include "tests/robot/remote/link_test_support.h"

namespace fbn::robot::remote {
namespace {

/// The link carries doubles exactly and a sliced wait replays the backend's physics steps one by
/// one, so poses and times through the link equal those driven directly.
constexpr double kLinkPose_m = 1e-12;
constexpr double kLinkTime_s = 1e-12;
/// A timeout ends on the step at or just before the deadline (the backend's own: at or after):
/// one 1/240 s step at the B12's top speed (0.4 m/s) apart.
constexpr double kOneStepAtTopSpeed_m = 0.4 / 240.0;
constexpr double kOneStep_s = 1.0 / 240.0;
constexpr double kMotionTimeout_s = 30.0;
/// The bound for an endpoint with nobody listening.
constexpr double kNobodyListeningBound_s = 5.0;

double Distance(const nav::Pose2& a, const nav::Pose2& b) {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

/// A served simulator, its robot server and the thread serving it.
struct Served {
  explicit Served(const sim::Scene& scene, RobotServerOptions options = {})
      : backend(scene), server(backend.robot(), LoopbackAnyPort(), std::move(options)) {
    serving.emplace(std::vector<LinkServer*>{&server});
  }
  void Stop() { serving.reset(); }  // after this the test may touch the backend
  SimBackend backend;
  RobotServer server;
  std::optional<ServingThread> serving;
};

TEST(RemoteRobot, MotionsThroughTheLinkEndWhereTheSameMotionsDrivenDirectlyEnd) {
  const sim::Scene scene = OpenFloor();
  Served served(scene);
  RemoteRobot robot(served.server.endpoint());
  ASSERT_TRUE(robot.status().ok()) << robot.status().message;
  EXPECT_EQ(robot.clock(), HalClock::kSimulated);
  SimBackend direct(scene);

  ASSERT_TRUE(robot.TranslateRelative(0.5).ok());
  ASSERT_TRUE(direct.robot().TranslateRelative(0.5).ok());
  const MotionResult remote = robot.WaitUntilIdle(kMotionTimeout_s);
  const MotionResult local = direct.robot().WaitUntilIdle(kMotionTimeout_s);
  ASSERT_EQ(remote.outcome, MotionOutcome::kDone) << remote.status.message;
  EXPECT_NEAR(remote.end_time_s, local.end_time_s, kLinkTime_s);
  EXPECT_NEAR(Distance(robot.odometry_pose(), direct.robot().odometry_pose()), 0.0, kLinkPose_m);
  EXPECT_NEAR(Distance(robot.odometry_pose(), scene.robot.start), 0.5, 1e-3) << "0.5 m driven";

  ASSERT_TRUE(robot.RotateRelative(std::numbers::pi / 2.0).ok());
  ASSERT_TRUE(direct.robot().RotateRelative(std::numbers::pi / 2.0).ok());
  EXPECT_EQ(robot.WaitUntilIdle(kMotionTimeout_s).outcome, MotionOutcome::kDone);
  direct.robot().WaitUntilIdle(kMotionTimeout_s);
  EXPECT_NEAR(robot.odometry_pose().yaw_rad, direct.robot().odometry_pose().yaw_rad, kLinkPose_m);
  EXPECT_FALSE(robot.moving());
  EXPECT_TRUE(robot.health().connected);

  served.Stop();
  const nav::Pose2 truth = served.backend.world().ground_truth_pose();
  EXPECT_NEAR(Distance(truth, direct.world().ground_truth_pose()), 0.0, kLinkPose_m);
}

TEST(RemoteRobot, ABumpArrivesThroughTheLinkAsOnTheBackend) {
  const sim::Scene scene = BoxAhead();
  Served served(scene);
  RemoteRobot robot(served.server.endpoint());
  SimBackend direct(scene);
  ASSERT_TRUE(robot.TranslateRelative(2.0).ok());
  direct.robot().TranslateRelative(2.0);
  const MotionResult remote = robot.WaitUntilIdle(kMotionTimeout_s);
  const MotionResult local = direct.robot().WaitUntilIdle(kMotionTimeout_s);
  ASSERT_EQ(local.outcome, MotionOutcome::kBumped);
  ASSERT_EQ(remote.outcome, MotionOutcome::kBumped);
  ASSERT_TRUE(remote.bump.has_value());
  EXPECT_EQ(remote.bump->switch_index, local.bump->switch_index);
  EXPECT_EQ(remote.bump->switch_name, "front");
  EXPECT_NEAR(remote.bump->time_s, local.bump->time_s, kLinkTime_s);
  EXPECT_EQ(robot.bump_mask(), direct.robot().bump_mask());
  EXPECT_EQ(robot.bump_mask(), 1u);
}

TEST(RemoteRobot, WaitUntilIdleTimesOutOnTheRobotsClockAndHaltsIt) {
  constexpr double kShortTimeout_s = 0.5;
  const sim::Scene scene = OpenFloor();
  Served served(scene);
  RemoteRobot robot(served.server.endpoint());
  SimBackend direct(scene);
  robot.TranslateRelative(2.0);
  direct.robot().TranslateRelative(2.0);
  const MotionResult remote = robot.WaitUntilIdle(kShortTimeout_s);
  const MotionResult local = direct.robot().WaitUntilIdle(kShortTimeout_s);
  ASSERT_EQ(remote.outcome, MotionOutcome::kTimeout);
  EXPECT_NEAR(remote.end_time_s, kShortTimeout_s, kOneStep_s);
  // Halted: it comes to rest where the backend's own timeout (halt, settle) leaves it.
  ASSERT_EQ(robot.WaitUntilIdle(kMotionTimeout_s).outcome, MotionOutcome::kDone);
  ASSERT_EQ(local.outcome, MotionOutcome::kTimeout);
  EXPECT_NEAR(Distance(robot.odometry_pose(), direct.robot().odometry_pose()), 0.0,
              kOneStepAtTopSpeed_m);
  EXPECT_LT(Distance(robot.odometry_pose(), scene.robot.start), 1.0) << "well short of 2 m";
}

TEST(RemoteRobot, WaitLetsTheDurationPassAsOnTheBackend) {
  const sim::Scene scene = OpenFloor();
  Served served(scene);
  RemoteRobot robot(served.server.endpoint());
  SimBackend direct(scene);
  robot.TranslateRelative(1.0);
  direct.robot().TranslateRelative(1.0);
  const MotionResult remote = robot.Wait(0.7);
  const MotionResult local = direct.robot().Wait(0.7);
  ASSERT_EQ(remote.outcome, MotionOutcome::kDone);
  EXPECT_NEAR(remote.end_time_s, local.end_time_s, kLinkTime_s);
  EXPECT_NEAR(Distance(robot.odometry_pose(), direct.robot().odometry_pose()), 0.0, kLinkPose_m);
  EXPECT_TRUE(robot.moving()) << "1 m takes longer than 0.7 s";
}

TEST(RemoteRobot, ALostHeartbeatHaltsTheRobotWithinTheTimeout) {
  std::mutex mutex;
  std::optional<std::chrono::steady_clock::time_point> halted_at;
  RobotServerOptions options;
  options.log = [&](const std::string& line) {
    if (line.find("heartbeat lost") == std::string::npos) return;
    std::lock_guard<std::mutex> lock(mutex);
    halted_at = std::chrono::steady_clock::now();
  };
  const sim::Scene scene = OpenFloor();
  Served served(scene, options);
  // A navigator that drives, then dies: a raw peer that stops sending (no bye, no heartbeat).
  constexpr std::uint64_t kSession = 77;
  RawPeer navigator(served.server.endpoint());
  ASSERT_TRUE(navigator.Ask({1, kSession, Hello{Role::kRobot}})->ok());
  ASSERT_TRUE(navigator.Ask({2, kSession, RobotCommand{TranslateCommand{2.0}}})->ok());
  const std::optional<DecodeResult> moving =
      navigator.Ask({3, kSession, RobotCommand{WaitCommand{0.5}}});
  const auto last_message = std::chrono::steady_clock::now();
  ASSERT_TRUE(moving && moving->ok());
  ASSERT_TRUE(std::get<RobotReply>(moving->message.body).state.moving);

  while (!served.server.counters().heartbeat_halts && SecondsSince(last_message) < 2.0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(served.server.counters().heartbeat_halts, 1);
  std::optional<std::chrono::steady_clock::time_point> halt;
  {
    std::lock_guard<std::mutex> lock(mutex);
    halt = halted_at;
  }
  ASSERT_TRUE(halt.has_value());
  const double halt_after_s = std::chrono::duration<double>(*halt - last_message).count();
  std::cout << "heartbeat lost: the robot server halted the robot " << halt_after_s
            << " s after the navigator's last message (server measured "
            << served.server.counters().last_silence_s << " s of silence; timeout "
            << options.heartbeat_timeout_s << " s, client heartbeat period "
            << LinkOptions{}.heartbeat_period_s << " s)\n";
  EXPECT_GE(served.server.counters().last_silence_s, options.heartbeat_timeout_s);
  EXPECT_LE(halt_after_s, options.heartbeat_timeout_s + options.poll_period_s + kSchedulingSlack_s);
  EXPECT_LE(options.heartbeat_timeout_s, kMaxHeartbeatPeriod_s);
  EXPECT_FALSE(served.server.attached());

  // The navigator's next command (had it lived) learns of the halt.
  const std::optional<DecodeResult> late = navigator.Ask({4, kSession, RobotCommand{StateQuery{}}});
  ASSERT_TRUE(late && late->ok());
  const auto& refused = std::get<ErrorReply>(late->message.body);
  EXPECT_EQ(refused.status.error, HalError::kDisconnected);
  EXPECT_NE(refused.status.message.find("heartbeat lost"), std::string::npos);

  served.Stop();
  ASSERT_EQ(served.backend.robot().WaitUntilIdle(kMotionTimeout_s).outcome, MotionOutcome::kDone);
  EXPECT_LT(Distance(served.backend.robot().odometry_pose(), scene.robot.start), 0.5)
      << "halted after 0.5 s of a 2 m translation";
}

TEST(RemoteRobot, ANavigatorBusyComputingStaysAliveOnItsHeartbeat) {
  constexpr double kComputing_s = 1.0;
  const LinkOptions options;
  const sim::Scene scene = OpenFloor();
  Served served(scene);
  RemoteRobot robot(served.server.endpoint(), options);
  SimBackend direct(scene);
  robot.TranslateRelative(1.0);
  direct.robot().TranslateRelative(1.0);
  std::this_thread::sleep_for(std::chrono::duration<double>(kComputing_s));
  EXPECT_EQ(served.server.counters().heartbeat_halts, 0);
  EXPECT_GE(served.server.counters().heartbeats,
            static_cast<int>(kComputing_s / options.heartbeat_period_s) / 2)
      << "heartbeats every " << options.heartbeat_period_s << " s";
  ASSERT_EQ(robot.WaitUntilIdle(kMotionTimeout_s).outcome, MotionOutcome::kDone);
  direct.robot().WaitUntilIdle(kMotionTimeout_s);
  EXPECT_NEAR(Distance(robot.odometry_pose(), direct.robot().odometry_pose()), 0.0, kLinkPose_m)
      << "the whole metre, not halted";
}

TEST(RemoteRobot, AServerThatStopsIsAFaultNamingTheEndpointWithinTheReplyTimeout) {
  const LinkOptions options;
  auto served = std::make_unique<Served>(OpenFloor());
  RemoteRobot robot(served->server.endpoint(), options);
  ASSERT_TRUE(robot.Halt().ok());
  const std::string endpoint = robot.endpoint().ToString();
  served.reset();  // the server is gone: its socket closed
  const auto start = std::chrono::steady_clock::now();
  const HalStatus status = robot.TranslateRelative(0.5);
  const double elapsed_s = SecondsSince(start);
  std::cout << "robot server stopped: the command failed after " << elapsed_s
            << " s (reply timeout " << options.reply_timeout_s << " s)\n";
  EXPECT_EQ(status.error, HalError::kDisconnected);
  EXPECT_EQ(status.message, endpoint + ": the robot server did not answer within 1 s");
  EXPECT_LE(elapsed_s, options.reply_timeout_s + kSchedulingSlack_s);
  EXPECT_FALSE(robot.health().connected);
  EXPECT_NE(robot.health().detail.find(endpoint), std::string::npos);
  const MotionResult wait = robot.WaitUntilIdle(kMotionTimeout_s);
  EXPECT_EQ(wait.outcome, MotionOutcome::kFault);
  EXPECT_EQ(wait.status.error, HalError::kDisconnected);
}

TEST(RemoteRobot, NobodyListeningIsAnErrorNamingTheEndpointWithinFiveSeconds) {
  Endpoint dead;
  {
    Served gone(OpenFloor());
    dead = gone.server.endpoint();
  }
  const auto start = std::chrono::steady_clock::now();
  RemoteRobot robot(dead);
  const double elapsed_s = SecondsSince(start);
  std::cout << "nobody listening: the robot client gave up after " << elapsed_s << " s\n";
  EXPECT_LT(elapsed_s, kNobodyListeningBound_s);
  EXPECT_EQ(robot.status().error, HalError::kDisconnected);
  EXPECT_EQ(robot.status().message, dead.ToString() + ": no robot server answered within 3 s");
  EXPECT_FALSE(robot.health().connected);
}

TEST(RemoteRobot, APeerOfAnotherVersionIsRefusedAndNothingMoves) {
  const sim::Scene scene = OpenFloor();
  Served served(scene);
  constexpr std::uint64_t kSession = 5;
  RawPeer peer(served.server.endpoint());
  ASSERT_TRUE(peer.Ask({1, kSession, Hello{Role::kRobot}})->ok()) << "attached at version 1";
  peer.Send(EncodeAtVersion({2, kSession, RobotCommand{TranslateCommand{1.0}}}, 2));
  const std::optional<std::string> reply = peer.Receive(2.0);
  ASSERT_TRUE(reply.has_value());
  const DecodeResult decoded = DecodeMessage(*reply);
  ASSERT_TRUE(decoded.ok());
  const auto& refused = std::get<ErrorReply>(decoded.message.body);
  EXPECT_EQ(refused.status.error, HalError::kProtocol);
  EXPECT_EQ(refused.status.message,
            "robot server speaks protocol version 1, the request was version 2");
  // A version-2 hello is refused the same way.
  peer.Send(EncodeAtVersion({3, 6, Hello{Role::kRobot}}, 2));
  ASSERT_TRUE(peer.Receive(2.0).has_value());
  served.Stop();
  EXPECT_EQ(served.server.counters().wrong_version, 2);
  EXPECT_EQ(served.server.counters().commands, 0);
  EXPECT_FALSE(served.backend.robot().moving());
  served.backend.robot().Wait(1.0);
  EXPECT_EQ(Distance(served.backend.robot().odometry_pose(), scene.robot.start), 0.0)
      << "no motion";
}

TEST(RemoteRobot, AServerOfAnotherVersionIsAProtocolErrorNamingBothVersions) {
  zmq::context_t context;
  zmq::socket_t fake(context, zmq::socket_type::router);
  fake.set(zmq::sockopt::linger, 0);
  fake.bind(LoopbackAnyPort().ZmqAddress());
  const Endpoint endpoint = ParseEndpoint(fake.get(zmq::sockopt::last_endpoint)).endpoint.value();
  std::thread answer([&] {
    zmq::pollitem_t item{fake.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, std::chrono::milliseconds(3000));
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(fake, std::back_inserter(parts), zmq::recv_flags::dontwait)) return;
    const DecodeResult hello = DecodeMessage(parts.back().to_string_view());
    const std::string bytes =
        EncodeAtVersion({hello.message.request_id, hello.message.session_id,
                         HelloReply{Role::kRobot, HalClock::kSystem, std::nullopt, RobotState{}}},
                        2);
    std::vector<zmq::const_buffer> out{zmq::buffer(parts.front().to_string_view()),
                                       zmq::buffer(bytes)};
    zmq::send_multipart(fake, out);
  });
  RemoteRobot robot(endpoint);
  answer.join();
  EXPECT_EQ(robot.status().error, HalError::kProtocol);
  EXPECT_EQ(
      robot.status().message,
      endpoint.ToString() + ": the robot server speaks protocol version 2, this build speaks 1");
}

TEST(RemoteRobot, MalformedBytesGetAnErrorReplyAndTheServerServesOn) {
  const sim::Scene scene = OpenFloor();
  Served served(scene);
  RawPeer peer(served.server.endpoint());
  peer.Send(std::string("\x0a\xff\xff\xff\xff\x0f trailing garbage", 22));
  const std::optional<std::string> reply = peer.Receive(2.0);
  ASSERT_TRUE(reply.has_value());
  const DecodeResult decoded = DecodeMessage(*reply);
  ASSERT_TRUE(decoded.ok());
  const auto& refused = std::get<ErrorReply>(decoded.message.body);
  EXPECT_EQ(refused.status.error, HalError::kProtocol);
  EXPECT_EQ(refused.status.message.rfind("robot server: malformed request: ", 0), 0u)
      << refused.status.message;

  RemoteRobot robot(served.server.endpoint());
  ASSERT_TRUE(robot.TranslateRelative(0.2).ok()) << "the server survived";
  EXPECT_EQ(robot.WaitUntilIdle(kMotionTimeout_s).outcome, MotionOutcome::kDone);
  EXPECT_EQ(served.server.counters().malformed, 1);
}

TEST(RemoteRobot, OneClientDrivesAtATime) {
  Served served(OpenFloor());
  auto first = std::make_unique<RemoteRobot>(served.server.endpoint());
  ASSERT_TRUE(first->status().ok());
  RemoteRobot second(served.server.endpoint());
  EXPECT_EQ(second.status().error, HalError::kDevice);
  EXPECT_NE(second.status().message.find("another client"), std::string::npos)
      << second.status().message;
  first.reset();  // says bye: the robot is halted and free
  EXPECT_TRUE(second.Halt().ok()) << "attaches once the first client is gone";
  EXPECT_EQ(served.server.counters().detaches, 1);
}

TEST(RemoteRobot, InterruptHaltsTheRobotAndEndsTheWait) {
  const sim::Scene scene = OpenFloor();
  Served served(scene);
  RemoteRobot robot(served.server.endpoint());
  robot.TranslateRelative(2.0);
  robot.Interrupt();
  const MotionResult interrupted = robot.WaitUntilIdle(kMotionTimeout_s);
  EXPECT_EQ(interrupted.outcome, MotionOutcome::kFault);
  EXPECT_EQ(interrupted.status.error, HalError::kInterrupted);
  ASSERT_EQ(robot.WaitUntilIdle(kMotionTimeout_s).outcome, MotionOutcome::kDone);
  EXPECT_LT(Distance(robot.odometry_pose(), scene.robot.start), kOneStepAtTopSpeed_m)
      << "halted before it went anywhere";
}

TEST(RemoteRobot, BadCommandValuesAreRefusedAtTheDoor) {
  Served served(OpenFloor());
  RemoteRobot robot(served.server.endpoint());
  EXPECT_EQ(robot.TranslateRelative(std::nan("")).error, HalError::kDevice);
  EXPECT_EQ(robot.RotateRelative(2e3).error, HalError::kDevice);
  EXPECT_EQ(robot.Wait(std::nan("")).outcome, MotionOutcome::kFault);
  EXPECT_THROW(RemoteRobot(served.server.endpoint(), {.heartbeat_period_s = 0.5}),
               std::invalid_argument);
  EXPECT_EQ(served.server.counters().commands, 0);
}

}  // namespace
}  // namespace fbn::robot::remote
