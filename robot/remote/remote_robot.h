#pragma once
/// @file
/// A robot served by a RobotServer, behind the HAL's Robot: the `remote:tcp://HOST:PORT` robot
/// source (docs/remote.md).
///
/// The constructor connects and says hello (attaching this client's session to the server),
/// waiting up to LinkOptions::connect_timeout_s (3 s). Nobody answering is not an exception:
/// status() and health() say so ("tcp://127.0.0.1:5599: no robot server answered within 3 s"),
/// as they do for a server of another protocol version (kProtocol, naming both versions) or one
/// another client drives (kDevice).
///
/// Every command is one request answered within reply_timeout_s (1 s) or it is kDisconnected
/// naming the endpoint. Each reply carries the robot's state, from which odometry_pose(),
/// bump_mask(), moving() and health() answer (as of the last reply). After a link failure the
/// next call says hello again on a fresh socket first.
///
/// WaitUntilIdle(timeout_s) and Wait(duration_s) are loops of short server calls (slices of at
/// most ~0.1 s of wall time on the server, RobotServerOptions), so neither the server nor a dead
/// link ever holds the client long; the timeout counts on the robot's clock. On a timeout the
/// client halts the robot and returns kTimeout, on a link failure kFault (HalStatus naming the
/// endpoint; the server halts the robot itself once the heartbeat stops). Interrupt() is seen
/// between slices: the robot is halted and the wait returns kFault with kInterrupted.
///
/// A thread of the client sends a heartbeat every heartbeat_period_s (0.1 s) on a socket of its
/// own (started before the hello; a beat the socket refuses is retried within 5 ms), so a
/// navigator that computes for seconds between commands still counts as alive; when the process
/// dies the heartbeat stops and the server halts the robot. The destructor says bye (the server
/// halts the robot and detaches).
///
/// Not thread-safe: one caller at a time (Interrupt() excepted).

#include <cstdint>
#include <memory>

#include "nav/pose2.h"
#include "robot/hal/hal.h"
#include "robot/remote/endpoint.h"
#include "robot/remote/link_options.h"

namespace fbn::robot::remote {

class RemoteRobot final : public Robot {
 public:
  /// Throws std::invalid_argument for options ValidateLinkOptions rejects; never for the link.
  explicit RemoteRobot(const Endpoint& server, const LinkOptions& options = {});
  ~RemoteRobot() override;
  RemoteRobot(const RemoteRobot&) = delete;
  RemoteRobot& operator=(const RemoteRobot&) = delete;

  HalStatus TranslateRelative(double distance_m) override;
  HalStatus RotateRelative(double angle_rad) override;
  HalStatus SetTranslateVelocity(double velocity_mps) override;
  HalStatus SetRotateVelocity(double velocity_radps) override;
  HalStatus Halt() override;
  MotionResult WaitUntilIdle(double timeout_s) override;
  MotionResult Wait(double duration_s) override;
  nav::Pose2 odometry_pose() const override;
  std::uint8_t bump_mask() const override;
  bool moving() const override;
  /// The served robot's health, or {false, why} when the link is down.
  RobotHealth health() const override;
  /// The server's clock from the hello (kSystem until a hello succeeded).
  HalClock clock() const override;
  void Interrupt() noexcept override;

  /// Ok after the last exchange with the server succeeded; otherwise why not.
  const HalStatus& status() const;
  const Endpoint& endpoint() const;
  ChannelCounters counters() const;
  /// Heartbeats the heartbeat thread has sent so far; thread-safe.
  int heartbeats_sent() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot::remote
