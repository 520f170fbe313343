#pragma once
/// @file
/// The timeouts of the link clients (RemoteCamera, RemoteRobot) and the log the servers write
/// (docs/remote.md, "Timeouts" and "Heartbeat").

#include <functional>
#include <string>

namespace fbn::robot::remote {

/// The bound on the heartbeat period: a dead navigator halts the robot soon enough.
inline constexpr double kMaxHeartbeatPeriod_s = 0.3;

struct LinkOptions {
  /// The hello the constructor sends: a server that does not answer in this time is not there.
  double connect_timeout_s = 3.0;
  /// Every later request. A camera's grab or a robot command answers in milliseconds, a wait
  /// slice in at most RobotServerOptions::max_slice_wall_s (0.1 s) plus the trip; one second
  /// leaves room for a slow link (the 100 ms-a-message fault) and notices a dead server soon.
  double reply_timeout_s = 1.0;
  /// RemoteRobot sends a heartbeat this often from a thread of its own, so a navigator that
  /// computes for seconds still counts as alive. 0 < period ≤ kMaxHeartbeatPeriod_s.
  double heartbeat_period_s = 0.1;
};

/// Throws std::invalid_argument naming every bad field (timeouts positive and finite, the
/// heartbeat period in (0, kMaxHeartbeatPeriod_s]).
void ValidateLinkOptions(const LinkOptions& options);

/// What a client channel counted.
struct ChannelCounters {
  int requests = 0;
  int replies = 0;
  int late_replies_dropped = 0;  ///< replies to requests that had timed out
  int timeouts = 0;
  int socket_resets = 0;  ///< new sockets after a timeout or a malformed reply
};

/// Where a server writes one line per event (a client attached, a heartbeat lost, a request
/// refused); empty: nowhere. Called from the thread that serves.
using LinkLog = std::function<void(const std::string& line)>;

}  // namespace fbn::robot::remote
