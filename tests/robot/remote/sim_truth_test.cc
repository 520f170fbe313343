// The simulation-only ground-truth query on the robot link, serving the real simulator on
// loopback: the truth a SimTruthClient gets is the served world's, exactly; a server of a real
// robot (no sim_truth) answers a clear error; a query from a second session neither attaches,
// nor disturbs the driver, nor keeps a lost driver alive; a truth the server cannot vouch for is
// not sent; a malformed reply, a dead or absent server are typed errors naming the endpoint.
#include "robot/remote/sim_truth_client.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "robot/remote/remote_robot.h"
#include "robot/remote/robot_server.h"
#include "robot/sim_backend/sim_backend.h"
#include "tests/robot/remote/link_test_support.h"

namespace fbn::robot::remote {
namespace {

/// A rotation through its quaternion on the wire and back: Eigen's conversions agree to a few
/// ulps. Translations, the base's pose and the time are carried exactly.
constexpr double kQuaternionRoundTrip = 1e-15;
/// Ground truth after a 0.5 m translate on the noise-free floor: the true displacement equals
/// the commanded one to the motion profile's stopping accuracy.
constexpr double kDriven_m = 0.5;
constexpr double kDrivenTolerance_m = 1e-3;
constexpr double kMotionTimeout_s = 30.0;
constexpr int kTimedQueries = 200;

double Distance(const nav::Pose2& a, const nav::Pose2& b) {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

SimTruth TruthOf(const sim::World& world) {
  return {world.ground_truth_pose(), world.time_s(), world.obstacle_poses_W()};
}

/// OpenFloor with three obstacles off the robot's path: a yawed fixed box, a lying cylinder and a
/// box that can be pushed (mass > 0), so the rotations are not all the identity.
sim::Scene ObstacleFloor() {
  sim::Scene scene = OpenFloor();
  sim::ObstacleSpec box;
  box.id = 1;
  box.position_W = {2.0, -2.0};
  box.yaw_rad = 0.6;
  box.size_m = {0.4, 0.3, 0.5};
  sim::ObstacleSpec cylinder;
  cylinder.id = 2;
  cylinder.shape = sim::ShapeType::kCylinder;
  cylinder.position_W = {-2.5, 2.5};
  cylinder.yaw_rad = -0.4;
  cylinder.radius_m = 0.1;
  cylinder.length_m = 0.6;
  cylinder.lying = true;
  sim::ObstacleSpec pushable = box;
  pushable.id = 3;
  pushable.position_W = {2.5, 2.5};
  pushable.yaw_rad = 0.0;
  pushable.mass_kg = 2.0;
  scene.obstacles = {box, cylinder, pushable};
  return scene;
}

/// A served simulator; `simulated` sets the server's sim_truth to read the backend's world (on
/// the serving thread, as the CLI's does).
struct Served {
  Served(const sim::Scene& scene, bool simulated, RobotServerOptions options = {})
      : backend(scene), server(backend.robot(), LoopbackAnyPort(), WithTruth(options, simulated)) {
    serving.emplace(std::vector<LinkServer*>{&server});
  }
  RobotServerOptions WithTruth(RobotServerOptions options, bool simulated) {
    if (simulated) options.sim_truth = [this] { return TruthOf(backend.world()); };
    return options;
  }
  void Stop() { serving.reset(); }  // after this the test may touch the backend
  SimBackend backend;
  RobotServer server;
  std::optional<ServingThread> serving;
};

void ExpectSameTruth(const SimTruth& got, const SimTruth& world) {
  EXPECT_EQ(got.pose_W.x_m, world.pose_W.x_m);
  EXPECT_EQ(got.pose_W.y_m, world.pose_W.y_m);
  EXPECT_EQ(got.pose_W.yaw_rad, world.pose_W.yaw_rad);
  EXPECT_EQ(got.time_s, world.time_s);
  ASSERT_EQ(got.obstacles_W.size(), world.obstacles_W.size());
  for (std::size_t i = 0; i < world.obstacles_W.size(); ++i) {
    EXPECT_EQ(got.obstacles_W[i].translation(), world.obstacles_W[i].translation()) << i;
    EXPECT_LE((got.obstacles_W[i].linear() - world.obstacles_W[i].linear()).cwiseAbs().maxCoeff(),
              kQuaternionRoundTrip)
        << i;
  }
}

TEST(SimTruth, TheTruthIsTheServedWorldsGroundTruthAfterAMotionThroughTheLink) {
  const sim::Scene scene = ObstacleFloor();
  Served served(scene, true);
  SimTruthClient truth(served.server.endpoint());
  const SimTruthResult before = truth.Query();
  ASSERT_TRUE(before.status.ok()) << before.status.message;
  EXPECT_EQ(before.truth.time_s, 0.0);
  ASSERT_EQ(before.truth.obstacles_W.size(), scene.obstacles.size());

  RemoteRobot robot(served.server.endpoint());
  ASSERT_TRUE(robot.TranslateRelative(kDriven_m).ok());
  const MotionResult motion = robot.WaitUntilIdle(kMotionTimeout_s);
  ASSERT_EQ(motion.outcome, MotionOutcome::kDone) << motion.status.message;
  const SimTruthResult after = truth.Query();
  ASSERT_TRUE(after.status.ok()) << after.status.message;
  EXPECT_EQ(after.truth.time_s, motion.end_time_s) << "the simulated time of the motion's end";
  EXPECT_NEAR(Distance(after.truth.pose_W, before.truth.pose_W), kDriven_m, kDrivenTolerance_m);

  std::vector<double> round_trips_ms;
  for (int i = 0; i < kTimedQueries; ++i) {
    const auto start = std::chrono::steady_clock::now();
    ASSERT_TRUE(truth.Query().status.ok());
    round_trips_ms.push_back(1e3 * SecondsSince(start));
  }
  std::sort(round_trips_ms.begin(), round_trips_ms.end());
  std::cout << "ground-truth query over loopback (" << scene.obstacles.size()
            << " obstacles): median " << round_trips_ms[kTimedQueries / 2] << " ms, p99 "
            << round_trips_ms[kTimedQueries * 99 / 100] << " ms over " << kTimedQueries
            << " queries\n";

  served.Stop();
  ExpectSameTruth(after.truth, TruthOf(served.backend.world()));
  EXPECT_EQ(served.server.counters().truth_queries, kTimedQueries + 2);
  EXPECT_EQ(truth.truths_received(), kTimedQueries + 2);
}

TEST(SimTruth, AServerOfARealRobotAnswersThatItIsNoSimulator) {
  std::vector<std::string> log;
  RobotServerOptions options;
  options.log = [&](const std::string& line) { log.push_back(line); };
  Served served(OpenFloor(), false, options);
  SimTruthClient truth(served.server.endpoint());
  for (int i = 0; i < 2; ++i) {
    const SimTruthResult result = truth.Query();
    EXPECT_EQ(result.status.error, HalError::kDevice);
    EXPECT_EQ(result.status.message,
              served.server.endpoint().ToString() +
                  ": robot server: the served robot is not a simulator: no ground truth");
  }
  served.Stop();
  EXPECT_EQ(served.server.counters().truth_queries, 2);
  EXPECT_EQ(served.server.counters().refused, 2);
  EXPECT_FALSE(served.server.attached());
  EXPECT_EQ(std::count_if(log.begin(), log.end(),
                          [](const std::string& line) {
                            return line.find("not a simulator") != std::string::npos;
                          }),
            1)
      << "logged once, then only counted";
}

TEST(SimTruth, QueriesFromASecondSessionDoNotDisturbTheAttachedDriver) {
  constexpr double kQuerying_s = 1.0;
  constexpr double kQueryPeriod_s = 0.01;
  const LinkOptions link;
  Served served(OpenFloor(), true);
  SimTruthClient truth(served.server.endpoint());
  EXPECT_TRUE(truth.Query().status.ok()) << "answered with no driver attached";
  EXPECT_FALSE(served.server.attached()) << "a query does not attach";

  RemoteRobot robot(served.server.endpoint());
  ASSERT_TRUE(robot.status().ok()) << robot.status().message;
  ASSERT_TRUE(robot.TranslateRelative(1.0).ok());
  const int heartbeats_before = served.server.counters().heartbeats;
  // The driver is busy computing (only its heartbeat thread talks) while the queries run.
  int queries = 0;
  const auto start = std::chrono::steady_clock::now();
  while (SecondsSince(start) < kQuerying_s) {
    const SimTruthResult result = truth.Query();
    ASSERT_TRUE(result.status.ok()) << result.status.message;
    ++queries;
    std::this_thread::sleep_for(std::chrono::duration<double>(kQueryPeriod_s));
  }
  const RobotServerCounters during = served.server.counters();
  std::cout << "second session: " << queries << " ground-truth queries in " << kQuerying_s
            << " s; the driver's heartbeats meanwhile " << during.heartbeats - heartbeats_before
            << " (period " << link.heartbeat_period_s << " s), heartbeat halts "
            << during.heartbeat_halts << "\n";
  EXPECT_TRUE(served.server.attached());
  EXPECT_EQ(during.heartbeat_halts, 0);
  EXPECT_EQ(during.hellos, 1) << "the driver's only";
  EXPECT_EQ(during.refused, 0);
  EXPECT_EQ(during.truth_queries, queries + 1);
  EXPECT_GE(during.heartbeats - heartbeats_before,
            static_cast<int>(kQuerying_s / link.heartbeat_period_s) / 2);

  const MotionResult motion = robot.WaitUntilIdle(kMotionTimeout_s);
  ASSERT_EQ(motion.outcome, MotionOutcome::kDone) << motion.status.message;
  EXPECT_NEAR(Distance(robot.odometry_pose(), OpenFloor().robot.start), 1.0, kDrivenTolerance_m)
      << "the whole metre, never halted";
  EXPECT_TRUE(robot.status().ok());
}

TEST(SimTruth, QueriesDoNotKeepADriverWhoseHeartbeatStoppedAlive) {
  RobotServerOptions options;
  Served served(OpenFloor(), true, options);
  // A driver that attaches, starts a motion and dies; it and a second session keep asking for
  // the truth. Neither counts as the driver's heartbeat.
  constexpr std::uint64_t kDriver = 77;
  RawPeer driver(served.server.endpoint());
  ASSERT_TRUE(driver.Ask({1, kDriver, Hello{Role::kRobot}})->ok());
  ASSERT_TRUE(driver.Ask({2, kDriver, RobotCommand{TranslateCommand{2.0}}})->ok());
  const auto last_command = std::chrono::steady_clock::now();
  SimTruthClient truth(served.server.endpoint());
  std::uint64_t request = 3;
  while (!served.server.counters().heartbeat_halts && SecondsSince(last_command) < 2.0) {
    ASSERT_TRUE(truth.Query().status.ok());
    const std::optional<DecodeResult> own = driver.Ask({request++, kDriver, SimTruthQuery{}});
    ASSERT_TRUE(own && own->ok());
    ASSERT_TRUE(std::holds_alternative<SimTruthReply>(own->message.body));
  }
  const RobotServerCounters counters = served.server.counters();
  std::cout << "queries kept coming (" << counters.truth_queries
            << "); the lost driver's robot was halted after " << counters.last_silence_s
            << " s of silence from it (timeout " << options.heartbeat_timeout_s << " s)\n";
  ASSERT_EQ(counters.heartbeat_halts, 1);
  EXPECT_GE(counters.last_silence_s, options.heartbeat_timeout_s);
  EXPECT_LE(counters.last_silence_s,
            options.heartbeat_timeout_s + options.poll_period_s + kSchedulingSlack_s);
  EXPECT_FALSE(served.server.attached());
}

TEST(SimTruth, ATruthTheServerCannotVouchForIsNotSent) {
  SimBackend backend(OpenFloor());
  RobotServerOptions options;
  std::optional<SimTruth> given;
  bool fail = false;
  options.sim_truth = [&]() -> std::optional<SimTruth> {
    if (fail) throw std::runtime_error("world gone");
    return given;
  };
  RobotServer server(backend.robot(), LoopbackAnyPort(), options);
  std::optional<ServingThread> serving(std::in_place, std::vector<LinkServer*>{&server});
  SimTruthClient truth(server.endpoint());
  const std::string who = server.endpoint().ToString() + ": robot server: ";

  SimTruthResult result = truth.Query();  // nullopt: no truth now
  EXPECT_EQ(result.status.error, HalError::kDevice);
  EXPECT_EQ(result.status.message, who + "the simulator has no ground truth to give now");
  serving.reset();
  given = SimTruth{{std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0}, 1.0, {}};
  serving.emplace(std::vector<LinkServer*>{&server});
  result = truth.Query();
  EXPECT_EQ(result.status.message,
            who +
                "the simulator's ground truth is invalid: sim_truth_reply.pose.x_m: not finite "
                "(nan)");
  serving.reset();
  fail = true;
  serving.emplace(std::vector<LinkServer*>{&server});
  result = truth.Query();
  EXPECT_EQ(result.status.message, who + "the simulator's ground truth failed: world gone");
  serving.reset();
  EXPECT_EQ(server.counters().truth_queries, 3);
}

TEST(SimTruth, AMalformedReplyIsAProtocolErrorNamingTheField) {
  zmq::context_t context;
  zmq::socket_t fake(context, zmq::socket_type::router);
  fake.set(zmq::sockopt::linger, 0);
  fake.bind(LoopbackAnyPort().ZmqAddress());
  const Endpoint endpoint = ParseEndpoint(fake.get(zmq::sockopt::last_endpoint)).endpoint.value();
  std::thread answer([&] {
    // Answer the query with an obstacle whose quaternion is not unit.
    zmq::pollitem_t item{fake.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, std::chrono::milliseconds(3000));
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(fake, std::back_inserter(parts), zmq::recv_flags::dontwait)) return;
    const DecodeResult query = DecodeMessage(parts.back().to_string_view());
    SimTruth sent;
    sent.obstacles_W.push_back(Eigen::Isometry3d::Identity());
    fbn::link::Envelope envelope;
    envelope.ParseFromString(
        EncodeMessage({query.message.request_id, query.message.session_id, SimTruthReply{sent}}));
    envelope.mutable_sim_truth_reply()->mutable_obstacles(0)->set_qx(0.5);
    const std::string bytes = envelope.SerializeAsString();
    std::vector<zmq::const_buffer> out{zmq::buffer(parts.front().to_string_view()),
                                       zmq::buffer(bytes)};
    zmq::send_multipart(fake, out);
  });
  SimTruthClient truth(endpoint);
  const SimTruthResult result = truth.Query();
  answer.join();
  EXPECT_EQ(result.status.error, HalError::kProtocol);
  EXPECT_EQ(result.status.message.rfind(endpoint.ToString() +
                                            ": the robot server sent a malformed reply: "
                                            "sim_truth_reply.obstacles[0].quaternion: norm 1.11803",
                                        0),
            0u)
      << result.status.message;
  EXPECT_EQ(truth.truths_received(), 0);
}

TEST(SimTruth, NobodyListeningOrAServerThatStopsIsDisconnectedWithinTheReplyTimeout) {
  const LinkOptions options;
  auto served = std::make_unique<Served>(OpenFloor(), true);
  const Endpoint endpoint = served->server.endpoint();
  SimTruthClient truth(endpoint, options);
  ASSERT_TRUE(truth.Query().status.ok());
  served.reset();  // the server is gone: its socket closed
  auto start = std::chrono::steady_clock::now();
  SimTruthResult result = truth.Query();
  const double stopped_s = SecondsSince(start);
  EXPECT_EQ(result.status.error, HalError::kDisconnected);
  EXPECT_EQ(result.status.message,
            endpoint.ToString() + ": the robot server did not answer within 1 s");
  EXPECT_LE(stopped_s, options.reply_timeout_s + kSchedulingSlack_s);
  EXPECT_EQ(truth.counters().socket_resets, 1) << "a fresh socket for the next query";

  SimTruthClient nobody(endpoint, options);
  start = std::chrono::steady_clock::now();
  result = nobody.Query();
  const double nobody_s = SecondsSince(start);
  std::cout << "ground-truth query: a stopped server failed after " << stopped_s
            << " s, nobody listening after " << nobody_s << " s (reply timeout "
            << options.reply_timeout_s << " s)\n";
  EXPECT_EQ(result.status.error, HalError::kDisconnected);
  EXPECT_EQ(result.status.message, endpoint.ToString() + ": no robot server answered within 1 s");
  EXPECT_LE(nobody_s, options.reply_timeout_s + kSchedulingSlack_s);
}

}  // namespace
}  // namespace fbn::robot::remote
