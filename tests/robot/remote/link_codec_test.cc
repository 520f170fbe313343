// The link messages on the wire: every kind round-trips exactly (a ground truth's rotations to
// rounding), and every way bytes can be bad is a typed DecodeResult naming the field (never an
// exception or an abort). Endpoints parse only as tcp://HOST:PORT.
#include "robot/remote/link_codec.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "robot/remote/endpoint.h"
#include "robot/remote/fbn_link.pb.h"

namespace fbn::robot::remote {
namespace {

namespace pb = ::fbn::link;

constexpr std::uint64_t kRequestId = 42;
constexpr std::uint64_t kSessionId = 0xfeedbeef;
constexpr int kWidth_px = 32;
constexpr int kHeight_px = 24;

nav::PinholeCamera SmallCamera() { return nav::PinholeCamera::Wat902a(kWidth_px, kHeight_px); }

Frame SmallFrame() {
  Frame frame;
  frame.model = SmallCamera();
  frame.frame.image.create(kHeight_px, kWidth_px, CV_8UC1);
  for (int i = 0; i < kWidth_px * kHeight_px; ++i) frame.frame.image.data[i] = i % 251;
  frame.frame.timestamp_s = 12.5;
  frame.sequence = 7;
  return frame;
}

LinkMessage Wrap(LinkBody body) { return {kRequestId, kSessionId, std::move(body)}; }

DecodeResult RoundTrip(const LinkBody& body) {
  const DecodeResult decoded = DecodeMessage(EncodeMessage(Wrap(body)));
  EXPECT_TRUE(decoded.ok()) << decoded.problem;
  EXPECT_EQ(decoded.message.request_id, kRequestId);
  EXPECT_EQ(decoded.message.session_id, kSessionId);
  return decoded;
}

/// The envelope of a valid frame, for corrupting one field at a time.
pb::Envelope FrameEnvelope() {
  pb::Envelope envelope;
  EXPECT_TRUE(envelope.ParseFromString(EncodeMessage(Wrap(SmallFrame()))));
  return envelope;
}

DecodeResult DecodeEnvelope(const pb::Envelope& envelope) {
  return DecodeMessage(envelope.SerializeAsString());
}

TEST(LinkCodec, FrameRoundTripsByteForByteWithItsModelAndTimestamp) {
  const Frame sent = SmallFrame();
  const DecodeResult decoded = RoundTrip(sent);
  const auto& got = std::get<Frame>(decoded.message.body);
  ASSERT_TRUE(got.status.ok());
  EXPECT_EQ(cv::norm(got.frame.image, sent.frame.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(got.frame.timestamp_s, sent.frame.timestamp_s);
  EXPECT_EQ(got.sequence, sent.sequence);
  ASSERT_TRUE(got.model.has_value());
  EXPECT_EQ(got.model->alpha_x_px(), sent.model->alpha_x_px());
  EXPECT_EQ(got.model->c_y_px(), sent.model->c_y_px());
  EXPECT_EQ(got.model->width_px(), kWidth_px);
}

TEST(LinkCodec, RobotMessagesRoundTripExactly) {
  RobotReply reply;
  reply.state = {{1.25, -0.5, 0.75}, 0b000101, true, {true, "simulated B12"}};
  WaitReply wait;
  wait.result.outcome = MotionOutcome::kBumped;
  wait.result.bump = BumpReport{2, "rear_left", 3.5};
  wait.result.end_time_s = 3.5;
  wait.start_time_s = 3.25;
  wait.at_rest = true;
  reply.wait = wait;
  const auto got = std::get<RobotReply>(RoundTrip(reply).message.body);
  EXPECT_EQ(got.state.odometry_W.x_m, 1.25);
  EXPECT_EQ(got.state.odometry_W.yaw_rad, 0.75);
  EXPECT_EQ(got.state.bump_mask, 0b000101);
  EXPECT_TRUE(got.state.moving);
  EXPECT_EQ(got.state.health.detail, "simulated B12");
  ASSERT_TRUE(got.wait.has_value());
  EXPECT_EQ(got.wait->result.outcome, MotionOutcome::kBumped);
  ASSERT_TRUE(got.wait->result.bump.has_value());
  EXPECT_EQ(got.wait->result.bump->switch_name, "rear_left");
  EXPECT_EQ(got.wait->start_time_s, 3.25);
  EXPECT_TRUE(got.wait->at_rest);
  EXPECT_FALSE(got.wait->duration_over);

  const auto command =
      std::get<RobotCommand>(RoundTrip(RobotCommand{RotateCommand{-1.5}}).message.body);
  EXPECT_EQ(std::get<RotateCommand>(command.command).angle_rad, -1.5);
  const auto zero =
      std::get<RobotCommand>(RoundTrip(RobotCommand{TranslateCommand{0.0}}).message.body);
  EXPECT_EQ(std::get<TranslateCommand>(zero.command).distance_m, 0.0) << "0 is a value, not absent";
}

TEST(LinkCodec, HelloCycleStatusAndErrorRoundTrip) {
  const auto hello = std::get<HelloReply>(
      RoundTrip(HelloReply{Role::kCamera, HalClock::kSimulated, SmallCamera(), std::nullopt})
          .message.body);
  EXPECT_EQ(hello.clock, HalClock::kSimulated);
  ASSERT_TRUE(hello.camera.has_value());
  EXPECT_EQ(hello.camera->height_px(), kHeight_px);

  CycleStatus status;
  status.cycle_index = 3;
  status.kind = "planned";
  status.outcome = "running";
  status.odometry_W = {0.5, 0.25, 0.1};
  status.goal_W = {2.5, 0.0};
  status.panels.push_back({"flow", std::string("\x89PNG\r\n\x1a\n", 8) + "rest"});
  const auto got = std::get<CycleStatus>(RoundTrip(status).message.body);
  EXPECT_EQ(got.cycle_index, 3);
  EXPECT_EQ(got.kind, "planned");
  EXPECT_EQ(got.goal_W.x(), 2.5);
  ASSERT_EQ(got.panels.size(), 1u);
  EXPECT_EQ(got.panels[0].png, status.panels[0].png);

  const auto error = std::get<ErrorReply>(
      RoundTrip(ErrorReply{{HalError::kDisconnected, "not attached"}}).message.body);
  EXPECT_EQ(error.status.error, HalError::kDisconnected);
  EXPECT_EQ(error.status.message, "not attached");
}

TEST(LinkCodec, GarbageIsUnparsableNotACrash) {
  const DecodeResult result = DecodeMessage("\xff\xff\xff\xff garbage");
  EXPECT_EQ(result.error, DecodeError::kUnparsable);
  EXPECT_NE(result.problem.find("not an FBN link envelope"), std::string::npos) << result.problem;
  EXPECT_EQ(DecodeMessage("").error, DecodeError::kMissingField) << "empty: no version";
}

TEST(LinkCodec, AnotherVersionIsNamedWithBoth) {
  pb::Envelope envelope = FrameEnvelope();
  envelope.set_protocol_version(2);
  const DecodeResult result = DecodeEnvelope(envelope);
  EXPECT_EQ(result.error, DecodeError::kWrongVersion);
  EXPECT_EQ(result.peer_version, 2u);
  EXPECT_EQ(result.problem, "peer speaks protocol version 2, this build speaks 1");
  EXPECT_EQ(result.message.request_id, kRequestId) << "the error reply needs the request id";
}

TEST(LinkCodec, ImageBytesThatAreNotWidthTimesHeightAreABadSize) {
  pb::Envelope envelope = FrameEnvelope();
  envelope.mutable_frame()->mutable_image()->pop_back();
  const DecodeResult result = DecodeEnvelope(envelope);
  EXPECT_EQ(result.error, DecodeError::kBadSize);
  EXPECT_EQ(result.problem, "frame.image: 767 bytes, expected 32 × 24 = 768");
}

TEST(LinkCodec, AFrameNotOfItsModelsSizeIsABadSize) {
  pb::Envelope envelope = FrameEnvelope();
  envelope.mutable_frame()->set_width_px(kWidth_px + 1);
  EXPECT_EQ(DecodeEnvelope(envelope).error, DecodeError::kBadSize);
}

TEST(LinkCodec, SizesBeyondTheLimitAreRefusedBeforeAnythingIsAllocated) {
  pb::Envelope envelope = FrameEnvelope();
  envelope.mutable_frame()->mutable_model()->set_width_px(kMaxImageSide_px + 1);
  const DecodeResult result = DecodeEnvelope(envelope);
  EXPECT_EQ(result.error, DecodeError::kBeyondLimits);
  EXPECT_EQ(result.problem, "frame.model.width_px: 4097 px not in 1 … 4096");
  const DecodeResult huge = DecodeMessage(std::string(kMaxMessageBytes + 1, '\0'));
  EXPECT_EQ(huge.error, DecodeError::kUnparsable);
}

TEST(LinkCodec, MissingFieldsAreNamed) {
  pb::Envelope envelope = FrameEnvelope();
  envelope.mutable_frame()->clear_timestamp_s();
  DecodeResult result = DecodeEnvelope(envelope);
  EXPECT_EQ(result.error, DecodeError::kMissingField);
  EXPECT_EQ(result.problem, "frame.timestamp_s: missing");

  pb::Envelope command;
  command.set_protocol_version(kProtocolVersion);
  command.mutable_robot_command()->mutable_translate();  // no distance
  result = DecodeEnvelope(command);
  EXPECT_EQ(result.error, DecodeError::kMissingField);
  EXPECT_EQ(result.problem, "robot_command.translate.distance_m: missing");

  pb::Envelope empty;
  empty.set_protocol_version(kProtocolVersion);
  EXPECT_EQ(DecodeEnvelope(empty).problem, "envelope.body: missing (or of a kind unknown here)");
}

TEST(LinkCodec, NonFiniteNumbersAreRefused) {
  pb::Envelope envelope;
  envelope.set_protocol_version(kProtocolVersion);
  envelope.mutable_robot_command()->mutable_rotate()->set_angle_rad(
      std::numeric_limits<double>::quiet_NaN());
  const DecodeResult result = DecodeEnvelope(envelope);
  EXPECT_EQ(result.error, DecodeError::kNotFinite);
  EXPECT_EQ(result.problem, "robot_command.rotate.angle_rad: not finite (nan)");

  pb::Envelope frame = FrameEnvelope();
  frame.mutable_frame()->set_timestamp_s(std::numeric_limits<double>::infinity());
  EXPECT_EQ(DecodeEnvelope(frame).error, DecodeError::kNotFinite);
}

TEST(LinkCodec, UnknownEnumValuesAreRefused) {
  pb::Envelope envelope;
  envelope.set_protocol_version(kProtocolVersion);
  envelope.mutable_hello()->set_role(static_cast<pb::Role>(7));
  const DecodeResult result = DecodeEnvelope(envelope);
  EXPECT_EQ(result.error, DecodeError::kUnknownEnum);
  EXPECT_EQ(result.problem, "hello.role: unknown value 7");
}

TEST(LinkCodec, InconsistentValuesAreRefused) {
  RobotReply reply;
  reply.wait = WaitReply{};
  reply.wait->result.outcome = MotionOutcome::kBumped;
  reply.wait->result.bump = BumpReport{0, "front", 1.0};
  pb::Envelope envelope;
  envelope.ParseFromString(EncodeMessage(Wrap(reply)));
  envelope.mutable_robot_reply()->mutable_wait()->mutable_result()->mutable_bump()->set_name(
      "rear");
  DecodeResult result = DecodeEnvelope(envelope);
  EXPECT_EQ(result.error, DecodeError::kBadValue);
  EXPECT_EQ(result.problem,
            "robot_reply.wait.result.bump.name: \"rear\" is not switch 0 (\"front\")");

  envelope.mutable_robot_reply()->mutable_state()->set_bump_mask(1u << 6);
  envelope.mutable_robot_reply()->mutable_wait()->mutable_result()->mutable_bump()->set_name(
      "front");
  EXPECT_EQ(DecodeEnvelope(envelope).error, DecodeError::kBeyondLimits) << "a seventh switch";

  CycleStatus status;
  status.kind = "planned";
  status.panels.push_back({"flow", "not a png"});
  result = DecodeMessage(EncodeMessage(Wrap(status)));
  EXPECT_EQ(result.error, DecodeError::kBadValue);
  EXPECT_EQ(result.problem, "cycle_status.panels[0].png: not a PNG file (no PNG signature)");
}

TEST(LinkCodec, CommandMagnitudesAndWaitDurationsHaveLimits) {
  EXPECT_EQ(DecodeMessage(EncodeMessage(Wrap(RobotCommand{TranslateCommand{2e3}}))).error,
            DecodeError::kBeyondLimits);
  const DecodeResult result = DecodeMessage(EncodeMessage(Wrap(RobotCommand{WaitCommand{-1.0}})));
  EXPECT_EQ(result.error, DecodeError::kBeyondLimits);
  EXPECT_EQ(result.problem, "robot_command.wait.duration_s: -1 s not in 0 … 100000 s");
}

/// A rotation through its quaternion and back: Eigen's conversions agree to a few ulps.
constexpr double kQuaternionRoundTrip = 1e-15;

SimTruth TwoObstacleTruth() {
  SimTruth truth;
  truth.pose_W = {-0.5, 0.5, 0.3};
  truth.time_s = 2.375;
  Eigen::Isometry3d upright = Eigen::Isometry3d::Identity();
  upright.translation() = Eigen::Vector3d(1.0, -0.25, 0.2);
  Eigen::Isometry3d tipped = Eigen::Isometry3d::Identity();
  tipped.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(std::numbers::pi / 2.0, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
  tipped.translation() = Eigen::Vector3d(-2.0, 1.5, 0.05);
  truth.obstacles_W = {upright, tipped};
  return truth;
}

pb::Envelope TruthEnvelope() {
  pb::Envelope envelope;
  EXPECT_TRUE(envelope.ParseFromString(EncodeMessage(Wrap(SimTruthReply{TwoObstacleTruth()}))));
  return envelope;
}

TEST(LinkCodec, SimTruthRoundTripsPoseAndTimeExactlyAndRotationsToRounding) {
  EXPECT_TRUE(std::holds_alternative<SimTruthQuery>(RoundTrip(SimTruthQuery{}).message.body));
  const SimTruth sent = TwoObstacleTruth();
  ASSERT_EQ(SimTruthProblem(sent), std::nullopt);
  const SimTruth got = std::get<SimTruthReply>(RoundTrip(SimTruthReply{sent}).message.body).truth;
  EXPECT_EQ(got.pose_W.x_m, sent.pose_W.x_m);
  EXPECT_EQ(got.pose_W.y_m, sent.pose_W.y_m);
  EXPECT_EQ(got.pose_W.yaw_rad, sent.pose_W.yaw_rad);
  EXPECT_EQ(got.time_s, sent.time_s);
  ASSERT_EQ(got.obstacles_W.size(), sent.obstacles_W.size());
  for (std::size_t i = 0; i < sent.obstacles_W.size(); ++i) {
    EXPECT_EQ(got.obstacles_W[i].translation(), sent.obstacles_W[i].translation()) << i;
    EXPECT_LE((got.obstacles_W[i].linear() - sent.obstacles_W[i].linear()).cwiseAbs().maxCoeff(),
              kQuaternionRoundTrip)
        << i;
  }
  const SimTruth none =
      std::get<SimTruthReply>(RoundTrip(SimTruthReply{SimTruth{}}).message.body).truth;
  EXPECT_TRUE(none.obstacles_W.empty()) << "a scene without obstacles";
}

TEST(LinkCodec, AMalformedSimTruthIsRefusedNamingTheField) {
  pb::Envelope envelope = TruthEnvelope();
  envelope.mutable_sim_truth_reply()->mutable_obstacles(1)->set_qw(2.0);
  DecodeResult result = DecodeEnvelope(envelope);
  EXPECT_EQ(result.error, DecodeError::kBadValue);
  EXPECT_EQ(result.problem.rfind("sim_truth_reply.obstacles[1].quaternion: norm ", 0), 0u)
      << result.problem;
  EXPECT_NE(result.problem.find("not unit within 1e-06"), std::string::npos) << result.problem;

  envelope = TruthEnvelope();
  pb::RigidPose& zero = *envelope.mutable_sim_truth_reply()->mutable_obstacles(0);
  zero.set_qw(0.0);
  zero.set_qx(0.0);
  zero.set_qy(0.0);
  zero.set_qz(0.0);
  EXPECT_EQ(DecodeEnvelope(envelope).error, DecodeError::kBadValue) << "a missing rotation";

  envelope = TruthEnvelope();
  envelope.mutable_sim_truth_reply()->mutable_pose()->set_x_m(
      std::numeric_limits<double>::quiet_NaN());
  result = DecodeEnvelope(envelope);
  EXPECT_EQ(result.error, DecodeError::kNotFinite);
  EXPECT_EQ(result.problem, "sim_truth_reply.pose.x_m: not finite (nan)");

  envelope = TruthEnvelope();
  envelope.mutable_sim_truth_reply()->mutable_obstacles(0)->set_qz(
      std::numeric_limits<double>::quiet_NaN());
  result = DecodeEnvelope(envelope);
  EXPECT_EQ(result.error, DecodeError::kNotFinite);
  EXPECT_EQ(result.problem, "sim_truth_reply.obstacles[0].qz: not finite (nan)");

  envelope = TruthEnvelope();
  envelope.mutable_sim_truth_reply()->mutable_obstacles(1)->set_z_m(
      std::numeric_limits<double>::infinity());
  EXPECT_EQ(DecodeEnvelope(envelope).problem, "sim_truth_reply.obstacles[1].z_m: not finite (inf)");

  envelope = TruthEnvelope();
  envelope.mutable_sim_truth_reply()->set_time_s(-0.5);
  result = DecodeEnvelope(envelope);
  EXPECT_EQ(result.error, DecodeError::kBeyondLimits);
  EXPECT_EQ(result.problem, "sim_truth_reply.time_s: -0.5 s, negative");

  envelope = TruthEnvelope();
  envelope.mutable_sim_truth_reply()->clear_time_s();
  EXPECT_EQ(DecodeEnvelope(envelope).problem, "sim_truth_reply.time_s: missing");
  envelope = TruthEnvelope();
  envelope.mutable_sim_truth_reply()->clear_pose();
  EXPECT_EQ(DecodeEnvelope(envelope).problem, "sim_truth_reply.pose: missing");
}

TEST(LinkCodec, MoreSimTruthObstaclesThanTheLimitAreRefused) {
  SimTruth truth;
  truth.obstacles_W.assign(kMaxTruthObstacles, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(DecodeMessage(EncodeMessage(Wrap(SimTruthReply{truth}))).ok()) << "the limit itself";
  truth.obstacles_W.push_back(Eigen::Isometry3d::Identity());
  const DecodeResult result = DecodeMessage(EncodeMessage(Wrap(SimTruthReply{truth})));
  EXPECT_EQ(result.error, DecodeError::kBeyondLimits);
  EXPECT_EQ(result.problem, "sim_truth_reply.obstacles: 4097 obstacles, more than 4096");
  EXPECT_EQ(SimTruthProblem(truth), result.problem) << "the server checks before it sends";
}

TEST(LinkCodec, SimTruthProblemNamesWhatAServerMustNotSend) {
  SimTruth truth = TwoObstacleTruth();
  truth.obstacles_W[1].linear() *= 1.01;  // not a rotation
  const std::optional<std::string> scaled = SimTruthProblem(truth);
  ASSERT_TRUE(scaled.has_value());
  EXPECT_EQ(scaled->rfind("sim_truth_reply.obstacles[1].rotation: not a rotation", 0), 0u)
      << *scaled;
  truth = TwoObstacleTruth();
  truth.obstacles_W[0].linear().col(2) *= -1.0;  // a reflection
  EXPECT_TRUE(SimTruthProblem(truth).has_value());
  truth = TwoObstacleTruth();
  truth.time_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(SimTruthProblem(truth), "sim_truth_reply.time_s: not finite (nan)");
}

TEST(Endpoint, ParsesTcpHostAndPortAndPrintsTheSame) {
  const EndpointParse parsed = ParseEndpoint("tcp://127.0.0.1:5599");
  ASSERT_TRUE(parsed.endpoint.has_value()) << parsed.problem;
  EXPECT_EQ(parsed.endpoint->host, "127.0.0.1");
  EXPECT_EQ(parsed.endpoint->port, 5599);
  EXPECT_EQ(parsed.endpoint->ToString(), "tcp://127.0.0.1:5599");
  const EndpointParse source = ParseEndpoint("remote:tcp://robot-base.local:65535");
  ASSERT_TRUE(source.endpoint.has_value()) << source.problem;
  EXPECT_EQ(source.endpoint->host, "robot-base.local");
  EXPECT_FALSE(ParseEndpoint("tcp://*:5600").endpoint.has_value()) << "\"*\" is for binding";
  EXPECT_EQ(ParseBindEndpoint("tcp://*:5600").endpoint->host, "*");
  EXPECT_EQ(ParseBindEndpoint("tcp://127.0.0.1:0").endpoint->port, 0);
  EXPECT_FALSE(ParseBindEndpoint("tcp://127.0.0.1:65536").endpoint.has_value());
}

TEST(Endpoint, AnythingElseIsAProblemNamingTheInput) {
  EXPECT_EQ(ParseEndpoint("remote:tcp://x").problem,
            "remote:tcp://x: expected tcp://HOST:PORT with PORT 1–65535");
  for (const char* bad : {"tcp://x:0", "tcp://x:65536", "tcp://x:+5", "tcp://:5", "udp://x:5",
                          "tcp://x:5 ", "tcp://a b:5", "ipc:///tmp/s", "5555", ""}) {
    const EndpointParse parsed = ParseEndpoint(bad);
    EXPECT_FALSE(parsed.endpoint.has_value()) << bad;
    EXPECT_EQ(parsed.problem.rfind(std::string(bad) + ": expected", 0), 0u) << parsed.problem;
  }
}

}  // namespace
}  // namespace fbn::robot::remote
