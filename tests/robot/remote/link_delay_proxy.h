#pragma once
/// @file
/// Test support: the "every message delayed by 100 ms" fault. A thread forwards between
/// a ROUTER that clients connect to and a DEALER connected to the real server, holding every
/// message `delay` in each direction (so a round trip takes twice the delay, and the spacing of
/// a stream — the heartbeat — is kept).

#include <atomic>
#include <chrono>
#include <deque>
#include <iterator>
#include <thread>
#include <utility>
#include <vector>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "robot/remote/endpoint.h"

namespace fbn::robot::remote {

class LinkDelayProxy {
 public:
  /// Listens on a free loopback port (endpoint()) and forwards to `server`.
  LinkDelayProxy(const Endpoint& server, std::chrono::milliseconds delay)
      : delay_(delay),
        frontend_(context_, zmq::socket_type::router),
        backend_(context_, zmq::socket_type::dealer) {
    frontend_.set(zmq::sockopt::linger, 0);
    backend_.set(zmq::sockopt::linger, 0);
    frontend_.bind(LoopbackAnyPort().ZmqAddress());
    const std::string bound = frontend_.get(zmq::sockopt::last_endpoint);
    endpoint_ = ParseEndpoint(bound).endpoint.value();
    backend_.connect(server.ZmqAddress());
    thread_ = std::thread([this] { Run(); });
  }
  ~LinkDelayProxy() {
    stop_.store(true);
    thread_.join();
  }
  LinkDelayProxy(const LinkDelayProxy&) = delete;
  LinkDelayProxy& operator=(const LinkDelayProxy&) = delete;

  /// Where clients connect.
  const Endpoint& endpoint() const { return endpoint_; }
  /// Messages forwarded so far, both ways.
  int forwarded() const { return forwarded_.load(); }

 private:
  using Clock = std::chrono::steady_clock;
  struct Held {
    Clock::time_point due;
    std::vector<zmq::message_t> parts;
  };

  /// Takes every message waiting on `from` into `queue`, due `delay_` from now.
  void Take(zmq::socket_t& from, std::deque<Held>& queue) {
    for (;;) {
      std::vector<zmq::message_t> parts;
      if (!zmq::recv_multipart(from, std::back_inserter(parts), zmq::recv_flags::dontwait)) return;
      queue.push_back({Clock::now() + delay_, std::move(parts)});
    }
  }
  /// Sends every message of `queue` that is due on `to`.
  void Release(std::deque<Held>& queue, zmq::socket_t& to) {
    while (!queue.empty() && queue.front().due <= Clock::now()) {
      zmq::send_multipart(to, queue.front().parts, zmq::send_flags::dontwait);
      queue.pop_front();
      ++forwarded_;
    }
  }
  void Run() {
    constexpr auto kTick = std::chrono::milliseconds(1);
    while (!stop_.load()) {
      zmq::pollitem_t items[] = {{frontend_.handle(), 0, ZMQ_POLLIN, 0},
                                 {backend_.handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 2, kTick);
      Take(frontend_, to_server_);
      Take(backend_, to_client_);
      Release(to_server_, backend_);
      Release(to_client_, frontend_);
    }
  }

  std::chrono::milliseconds delay_;
  zmq::context_t context_;
  zmq::socket_t frontend_;  ///< clients connect here (ROUTER: prepends the client's identity)
  zmq::socket_t backend_;   ///< to the server (DEALER: the identity travels as a frame)
  Endpoint endpoint_;
  std::deque<Held> to_server_, to_client_;
  std::atomic<int> forwarded_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace fbn::robot::remote
