#pragma once
/// @file
/// The robot command daemon's core: any Robot served on a bind endpoint (docs/remote.md).
///
/// One client drives the robot at a time. A client attaches with a hello (its session id) and
/// then sends commands; every reply carries the robot's state after the command. A hello from
/// another session while one is attached is refused (kDevice); so is every command from a
/// session that is not attached (kDisconnected, "say hello first").
///
/// Heartbeat: while a client is attached, any message from it (a command, or the heartbeat its
/// RemoteRobot sends every 0.1 s) counts as alive. No message for heartbeat_timeout_s (0.3 s)
/// and the server calls Robot::Halt(), logs it, counts it and detaches the client; its next
/// command is refused with "heartbeat lost", so a navigator that was cut off learns of the halt
/// instead of driving on. A Bye also halts and detaches.
///
/// Waits are sliced so the server never blocks long: a Wait or WaitSlice runs Robot::Wait in
/// steps of wait_step_s (the simulator's physics step, so a sliced wait ends on the same step
/// as the backend's own WaitUntilIdle) until the duration is over, the axes rest (WaitSlice), a
/// bump or fault, or max_slice_wall_s of wall time has passed; the client asks again for the
/// rest (RemoteRobot::WaitUntilIdle). Between requests, every poll period, the server calls
/// Robot::Service(), so a base's host watchdog is fed while the client's next request is on its
/// way; the watchdog then guards against a stalled server, the heartbeat against a lost client.
///
/// Ground truth (simulation only, robot/remote/sim_truth.h): a SimTruthQuery is answered from
/// any session, attached or not, with what RobotServerOptions::sim_truth returns. It never
/// attaches, never refuses or detaches the attached client and does not count as its sign of
/// life. Without sim_truth (a real robot) the answer is an ErrorReply (kDevice, "robot server:
/// the served robot is not a simulator: no ground truth"); so is a truth the callback could not
/// give (nullopt, an exception) or one SimTruthProblem rejects.
///
/// Malformed requests and requests of another protocol version get an ErrorReply and a log line;
/// they never move the robot. Single-threaded: the robot is called only from the thread that
/// serves.

#include <atomic>
#include <functional>
#include <memory>
#include <optional>

#include "robot/hal/hal.h"
#include "robot/remote/endpoint.h"
#include "robot/remote/link_options.h"
#include "robot/remote/link_server.h"
#include "robot/remote/sim_truth.h"

namespace fbn::robot::remote {

struct RobotServerOptions {
  /// Silence from the attached client after which the robot is halted. The client's heartbeat
  /// period (LinkOptions, 0.1 s) must be well below it; the issue bounds both by 0.3 s.
  double heartbeat_timeout_s = 0.3;
  double poll_period_s = kDefaultPollPeriod_s;  ///< Serve's idle wake-up; the check's granularity
  /// One Robot::Wait inside a sliced wait: 1/240 s is one step of the simulator's physics (it
  /// must be at least half the backend's step, or a sub-wait passes no time at all).
  double wait_step_s = 1.0 / 240.0;
  /// Wall time a sliced wait may hold the server.
  double max_slice_wall_s = 0.1;
  LinkLog log;  ///< one line per event
  /// Simulation only: the served simulator's ground truth now (the CLI sets it for sim: robots,
  /// reading sim::World). Called on the serving thread, so it may read the backend the server
  /// drives. Empty for a real robot: SimTruthQuery is then refused. nullopt: no truth now.
  std::function<std::optional<SimTruth>()> sim_truth;
};

/// Throws std::invalid_argument naming every bad field (all positive and finite; the heartbeat
/// timeout ≤ kMaxHeartbeatPeriod_s).
void ValidateRobotServerOptions(const RobotServerOptions& options);

/// What a robot server counted.
struct RobotServerCounters {
  int hellos = 0;
  int commands = 0;  ///< robot commands executed
  int heartbeats = 0;
  int heartbeat_halts = 0;  ///< halts for a lost heartbeat
  int detaches = 0;         ///< clients that said bye
  int malformed = 0;
  int wrong_version = 0;
  int refused = 0;        ///< hellos of a second client, commands of clients not attached, others
  int truth_queries = 0;  ///< SimTruthQuery received, answered or refused (also in `refused`)
  /// The silence (seconds) that triggered the last heartbeat halt, as measured by the server.
  double last_silence_s = 0.0;
};

class RobotServer final : public LinkServer {
 public:
  /// Binds at once (port 0: any free port, see endpoint()). Throws std::runtime_error naming the
  /// endpoint when it cannot bind, std::invalid_argument for bad options. `robot` must outlive
  /// the server. The destructor halts the robot if a client is still attached.
  RobotServer(Robot& robot, const Endpoint& bind, const RobotServerOptions& options = {});
  ~RobotServer() override;
  RobotServer(const RobotServer&) = delete;
  RobotServer& operator=(const RobotServer&) = delete;

  /// Serves until `stop` is set (ServeUntil with this server alone).
  void Serve(const std::atomic<bool>& stop);
  /// A snapshot; safe to call from any thread while another serves.
  RobotServerCounters counters() const;
  /// A client is attached now; safe to call from any thread.
  bool attached() const;

  const Endpoint& endpoint() const override;
  void HandlePending() override;
  void* poll_handle() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot::remote
