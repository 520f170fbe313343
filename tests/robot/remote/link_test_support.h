#pragma once
/// @file
/// Test support for the links: a thread serving link servers, a raw ZeroMQ peer that speaks
/// bytes (for other protocol versions and garbage), a wall clock, and the open-floor scene the
/// simulator is served with.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <iterator>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "robot/remote/endpoint.h"
#include "robot/remote/fbn_link.pb.h"
#include "robot/remote/link_codec.h"
#include "robot/remote/link_server.h"
#include "sim/scene.h"

namespace fbn::robot::remote {

/// Sanitizer builds (FBN_TEST_SANITIZED) run slower: timing slack is scaled by this.
#ifdef FBN_TEST_SANITIZED
inline constexpr double kSanitizerSlack = 4.0;
#else
inline constexpr double kSanitizerSlack = 1.0;
#endif
/// What the scheduler of a loaded 2-core machine may add to a timing figure.
inline constexpr double kSchedulingSlack_s = 0.1 * kSanitizerSlack;

/// Wall-clock seconds since `start`.
inline double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// Serves `servers` (ServeUntil) on a thread of its own until Stop() or destruction.
class ServingThread {
 public:
  explicit ServingThread(std::vector<LinkServer*> servers)
      : thread_([this, servers] { ServeUntil(servers, stop_); }) {}
  ~ServingThread() { Stop(); }
  void Stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// A DEALER peer that sends and receives raw bytes: another protocol version, garbage.
class RawPeer {
 public:
  explicit RawPeer(const Endpoint& server) : socket_(context_, zmq::socket_type::dealer) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.connect(server.ZmqAddress());
  }
  void Send(const std::string& bytes) { socket_.send(zmq::buffer(bytes), zmq::send_flags::none); }
  /// The next message, or nullopt after timeout_s.
  std::optional<std::string> Receive(double timeout_s) {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, std::chrono::milliseconds(static_cast<long>(timeout_s * 1000.0)));
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(socket_, std::back_inserter(parts), zmq::recv_flags::dontwait)) {
      return std::nullopt;
    }
    return parts.back().to_string();
  }
  /// Sends `message` and decodes the reply (nullopt: none within timeout_s).
  std::optional<DecodeResult> Ask(const LinkMessage& message, double timeout_s = 2.0) {
    Send(EncodeMessage(message));
    const std::optional<std::string> reply = Receive(timeout_s);
    if (!reply) return std::nullopt;
    return DecodeMessage(*reply);
  }

 private:
  zmq::context_t context_;
  zmq::socket_t socket_;
};

/// `message` encoded as a peer of protocol `version` would send it.
inline std::string EncodeAtVersion(const LinkMessage& message, std::uint32_t version) {
  fbn::link::Envelope envelope;
  envelope.ParseFromString(EncodeMessage(message));
  envelope.set_protocol_version(version);
  return envelope.SerializeAsString();
}

/// An open 8 × 8 m room without odometry noise; the robot at (-1, 0.5) heading 0.3 rad.
inline sim::Scene OpenFloor() {
  sim::Scene scene;
  scene.name = "link_open_floor";
  scene.room.size_x_m = 8.0;
  scene.room.size_y_m = 8.0;
  scene.robot.start = {-1.0, 0.5, 0.3};
  scene.goal_W = {3.0, 0.0};
  scene.noise.odometry = {};
  return scene;
}

/// OpenFloor with the robot at the origin heading +x and a box whose face is at x = 0.85 m.
inline sim::Scene BoxAhead() {
  sim::Scene scene = OpenFloor();
  scene.robot.start = {0.0, 0.0, 0.0};
  sim::ObstacleSpec box;
  box.id = 1;
  box.shape = sim::ShapeType::kBox;
  box.position_W = {1.0, 0.0};
  box.size_m = {0.3, 1.0, 0.4};
  scene.obstacles.push_back(box);
  return scene;
}

}  // namespace fbn::robot::remote
