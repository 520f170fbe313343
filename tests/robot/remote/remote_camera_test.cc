// The camera link on loopback, serving the real simulator: frames arrive byte for byte as the
// backend renders them, with their timestamp and model; a slow consumer gets the newest request
// served and no backlog; nobody listening, a server that stops and a peer of another protocol
// version are typed errors naming the endpoint, each within its stated time.
#include "robot/remote/remote_camera.h"

#include <chrono>
#include <iostream>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "robot/remote/camera_server.h"
#include "robot/sim_backend/sim_backend.h"
#include "tests/robot/remote/link_test_support.h"

namespace fbn::robot::remote {
namespace {

constexpr int kFramesCompared = 3;
/// The bound for an endpoint with nobody listening.
constexpr double kNobodyListeningBound_s = 5.0;

/// A port nobody listens on: one a server just gave back.
Endpoint DeadEndpoint() {
  struct NoCamera final : Camera {
    GrabResult Grab() override { return {}; }
    const nav::PinholeCamera& model() const override { return model_; }
    HalClock clock() const override { return HalClock::kSystem; }
    nav::PinholeCamera model_ = nav::PinholeCamera::Wat902a();
  } camera;
  CameraServer server(camera, LoopbackAnyPort());
  return server.endpoint();
}

bool SameModel(const nav::PinholeCamera& a, const nav::PinholeCamera& b) {
  return a.width_px() == b.width_px() && a.height_px() == b.height_px() &&
         a.alpha_x_px() == b.alpha_x_px() && a.alpha_y_px() == b.alpha_y_px() &&
         a.c_x_px() == b.c_x_px() && a.c_y_px() == b.c_y_px();
}

TEST(RemoteCamera, FramesAreTheServedBackendsBytesTimestampsAndModel) {
  const sim::Scene scene = OpenFloor();
  SimBackend served(scene);
  CameraServer server(served.camera(), LoopbackAnyPort());
  ServingThread serving({&server});
  RemoteCamera camera(server.endpoint());
  ASSERT_TRUE(camera.status().ok()) << camera.status().message;
  EXPECT_EQ(camera.clock(), HalClock::kSimulated);

  SimBackend direct(scene);
  EXPECT_TRUE(SameModel(camera.model(), direct.camera().model()));
  for (int i = 0; i < kFramesCompared; ++i) {
    const GrabResult remote = camera.Grab();
    const GrabResult local = direct.camera().Grab();
    ASSERT_TRUE(remote.status.ok()) << remote.status.message;
    ASSERT_TRUE(local.status.ok());
    EXPECT_EQ(remote.frame.image.type(), CV_8UC1);
    EXPECT_EQ(remote.frame.image.size(), local.frame.image.size());
    EXPECT_EQ(cv::norm(remote.frame.image, local.frame.image, cv::NORM_INF), 0.0) << "frame " << i;
    EXPECT_EQ(remote.frame.timestamp_s, local.frame.timestamp_s);
  }
  EXPECT_EQ(camera.frames_received(), kFramesCompared);
  serving.Stop();
  EXPECT_EQ(server.counters().frames_sent, kFramesCompared);
}

TEST(RemoteCamera, ASlowConsumerGetsTheNewestRequestServedAndNoBacklog) {
  constexpr int kRequests = 5;
  SimBackend served(OpenFloor());
  CameraServer server(served.camera(), LoopbackAnyPort());
  RawPeer consumer(server.endpoint());
  // Requests pile up while the server is busy (here: not serving yet), as they do for a
  // consumer that timed out and asked again.
  for (std::uint64_t id = 1; id <= kRequests; ++id) {
    consumer.Send(EncodeMessage({id, 1, GrabRequest{}}));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // let them arrive
  ServingThread serving({&server});
  const std::optional<std::string> reply = consumer.Receive(2.0);
  ASSERT_TRUE(reply.has_value());
  const DecodeResult decoded = DecodeMessage(*reply);
  ASSERT_TRUE(decoded.ok()) << decoded.problem;
  EXPECT_EQ(decoded.message.request_id, std::uint64_t{kRequests}) << "the newest is served";
  EXPECT_EQ(std::get<Frame>(decoded.message.body).sequence, 0u) << "and only it was grabbed";
  EXPECT_FALSE(consumer.Receive(0.3).has_value()) << "no backlog follows";
  serving.Stop();
  EXPECT_EQ(server.counters().superseded, kRequests - 1);
  EXPECT_EQ(server.counters().frames_sent, 1);
}

TEST(RemoteCamera, NobodyListeningIsAnErrorNamingTheEndpointWithinFiveSeconds) {
  const Endpoint dead = DeadEndpoint();
  const auto start = std::chrono::steady_clock::now();
  RemoteCamera camera(dead);
  const double elapsed_s = SecondsSince(start);
  std::cout << "nobody listening: the camera client gave up after " << elapsed_s << " s\n";
  EXPECT_LT(elapsed_s, kNobodyListeningBound_s);
  EXPECT_EQ(camera.status().error, HalError::kDisconnected);
  EXPECT_EQ(camera.status().message, dead.ToString() + ": no camera server answered within 3 s");
  const GrabResult grab = camera.Grab();
  EXPECT_EQ(grab.status.error, HalError::kDisconnected);
  EXPECT_NE(grab.status.message.find(dead.ToString()), std::string::npos);
  EXPECT_TRUE(grab.frame.image.empty());
}

TEST(RemoteCamera, AServerThatStopsIsDisconnectedNamingTheEndpointWithinTheReplyTimeout) {
  const LinkOptions options;
  SimBackend served(OpenFloor());
  std::optional<CameraServer> server(std::in_place, served.camera(), LoopbackAnyPort());
  std::optional<ServingThread> serving(std::in_place, std::vector<LinkServer*>{&*server});
  RemoteCamera camera(server->endpoint(), options);
  ASSERT_TRUE(camera.Grab().status.ok());
  serving.reset();
  server.reset();  // the server is gone: its socket closed
  const auto start = std::chrono::steady_clock::now();
  const GrabResult grab = camera.Grab();
  const double elapsed_s = SecondsSince(start);
  std::cout << "camera server stopped: Grab failed after " << elapsed_s << " s (reply timeout "
            << options.reply_timeout_s << " s)\n";
  EXPECT_EQ(grab.status.error, HalError::kDisconnected);
  EXPECT_EQ(grab.status.message,
            camera.endpoint().ToString() + ": the camera server did not answer within 1 s");
  EXPECT_LE(elapsed_s, options.reply_timeout_s + kSchedulingSlack_s);
  EXPECT_EQ(camera.counters().timeouts, 1);
}

TEST(RemoteCamera, AServerOfAnotherVersionIsAProtocolErrorNamingBothVersions) {
  zmq::context_t context;
  zmq::socket_t fake(context, zmq::socket_type::router);
  fake.set(zmq::sockopt::linger, 0);
  fake.bind(LoopbackAnyPort().ZmqAddress());
  const Endpoint endpoint = ParseEndpoint(fake.get(zmq::sockopt::last_endpoint)).endpoint.value();
  std::thread answer([&] {
    // Answer the hello as a version-2 camera server would.
    zmq::pollitem_t item{fake.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, std::chrono::milliseconds(3000));
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(fake, std::back_inserter(parts), zmq::recv_flags::dontwait)) return;
    const DecodeResult hello = DecodeMessage(parts.back().to_string_view());
    const LinkMessage reply{
        hello.message.request_id, hello.message.session_id,
        HelloReply{Role::kCamera, HalClock::kSystem, nav::PinholeCamera::Wat902a(), std::nullopt}};
    const std::string bytes = EncodeAtVersion(reply, kProtocolVersion + 1);
    std::vector<zmq::const_buffer> out{zmq::buffer(parts.front().to_string_view()),
                                       zmq::buffer(bytes)};
    zmq::send_multipart(fake, out);
  });
  RemoteCamera camera(endpoint);
  answer.join();
  EXPECT_EQ(camera.status().error, HalError::kProtocol);
  EXPECT_EQ(
      camera.status().message,
      endpoint.ToString() + ": the camera server speaks protocol version 2, this build speaks 1");
}

TEST(RemoteCamera, MalformedAndOtherVersionRequestsGetAnErrorReplyAndTheServerServesOn) {
  SimBackend served(OpenFloor());
  CameraServer server(served.camera(), LoopbackAnyPort());
  ServingThread serving({&server});
  RawPeer peer(server.endpoint());
  peer.Send("\x08\x01\x12garbage that is no envelope");
  std::optional<std::string> reply = peer.Receive(2.0);
  ASSERT_TRUE(reply.has_value());
  DecodeResult decoded = DecodeMessage(*reply);
  ASSERT_TRUE(decoded.ok()) << decoded.problem;
  const auto& malformed = std::get<ErrorReply>(decoded.message.body);
  EXPECT_EQ(malformed.status.error, HalError::kProtocol);
  EXPECT_NE(malformed.status.message.find("malformed request"), std::string::npos);

  peer.Send(EncodeAtVersion({9, 1, GrabRequest{}}, kProtocolVersion + 1));
  reply = peer.Receive(2.0);
  ASSERT_TRUE(reply.has_value());
  decoded = DecodeMessage(*reply);
  ASSERT_TRUE(decoded.ok());
  EXPECT_EQ(decoded.message.request_id, 9u);
  EXPECT_EQ(std::get<ErrorReply>(decoded.message.body).status.message,
            "camera server speaks protocol version 1, the request was version 2");

  RemoteCamera camera(server.endpoint());
  EXPECT_TRUE(camera.Grab().status.ok()) << "the server survived";
  serving.Stop();
  EXPECT_EQ(server.counters().malformed, 1);
  EXPECT_EQ(server.counters().wrong_version, 1);
  EXPECT_EQ(server.counters().frames_sent, 1) << "no frame for the refused requests";
}

}  // namespace
}  // namespace fbn::robot::remote
