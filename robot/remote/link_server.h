#pragma once
/// @file
/// What the link servers (CameraServer, RobotServer) share: one thread serves one or several of
/// them, polling their sockets together, so one backend (a simulator serving both its camera
/// and its robot) is only ever called from that thread.

#include <atomic>
#include <vector>

#include "robot/remote/endpoint.h"

namespace fbn::robot::remote {

/// How often a serving loop wakes up with nothing to do: the latency of `stop` and the
/// granularity of the robot server's heartbeat check.
inline constexpr double kDefaultPollPeriod_s = 0.01;

class LinkServer {
 public:
  virtual ~LinkServer() = default;
  /// Where the server is bound (a requested port 0 resolved).
  virtual const Endpoint& endpoint() const = 0;
  /// Handles every request waiting and the periodic checks (the heartbeat); never blocks
  /// longer than one backend call per request.
  virtual void HandlePending() = 0;
  /// The ZeroMQ socket to poll.
  virtual void* poll_handle() = 0;
};

/// Serves `servers` from this thread until `stop` is set: waits up to poll_period_s for a
/// request on any of them, then lets each handle what is pending. Returns within about
/// poll_period_s (plus one backend call) of `stop`.
void ServeUntil(const std::vector<LinkServer*>& servers, const std::atomic<bool>& stop,
                double poll_period_s = kDefaultPollPeriod_s);

}  // namespace fbn::robot::remote
