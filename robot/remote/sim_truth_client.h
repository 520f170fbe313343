#pragma once
/// @file
/// Simulation only: asks a RobotServer serving a simulator for its ground truth (the base's
/// pose, the simulated time, the obstacles' poses; robot/remote/sim_truth.h), so a second
/// process's simulator — a camera server's — can follow the robot server's world
/// (docs/remote.md, "Ground truth"). The navigator never uses it.
///
/// A query is answered from any session without attaching: it neither disturbs the client that
/// drives the robot (its attachment, its heartbeat) nor needs a hello. Nothing here blocks
/// longer than LinkOptions::reply_timeout_s (1 s); the constructor does not wait at all (ZeroMQ
/// connects in the background). Every failure is a HalStatus naming the endpoint:
///   - nobody answering: kDisconnected "tcp://127.0.0.1:5600: no robot server answered within
///     1 s" (before the first answer; after it "the robot server did not answer within 1 s");
///   - a real robot served: kDevice "tcp://…: robot server: the served robot is not a simulator:
///     no ground truth";
///   - another protocol version, a malformed reply (a non-unit quaternion, a NaN): kProtocol
///     naming both versions or the field.
/// A query that times out closes the socket and the next one opens a fresh one (as RemoteCamera
/// does), so a late reply is never taken for a new one.
///
/// Not thread-safe: one caller at a time.

#include <memory>

#include "robot/hal/hal.h"
#include "robot/remote/endpoint.h"
#include "robot/remote/link_options.h"
#include "robot/remote/sim_truth.h"

namespace fbn::robot::remote {

struct SimTruthResult {
  HalStatus status;  ///< ok, or why there is no truth (naming the endpoint)
  SimTruth truth;    ///< when status is ok
};

class SimTruthClient {
 public:
  /// Throws std::invalid_argument for options ValidateLinkOptions rejects; never for the link.
  /// Only reply_timeout_s is used (no hello, no heartbeat).
  explicit SimTruthClient(const Endpoint& server, const LinkOptions& options = {});
  ~SimTruthClient();
  SimTruthClient(const SimTruthClient&) = delete;
  SimTruthClient& operator=(const SimTruthClient&) = delete;

  /// The robot server's ground truth now, within reply_timeout_s.
  SimTruthResult Query();

  const Endpoint& endpoint() const;
  /// Queries answered with a truth so far.
  int truths_received() const;
  ChannelCounters counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot::remote
