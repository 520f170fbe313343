#include "robot/remote/robot_server.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <exception>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "robot/remote/link_codec.h"
#include "robot/remote/link_socket.h"

namespace fbn::robot::remote {
namespace {

constexpr const char* kName = "robot server";

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string SessionText(std::uint64_t session) {
  char text[24];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(session));
  return text;
}

/// The attached client.
struct Attachment {
  std::uint64_t session = 0;
  Clock::time_point last_seen;
};

/// A client halted for a lost heartbeat, told so on its next command.
struct LostClient {
  std::uint64_t session = 0;
  double silence_s = 0.0;
};

}  // namespace

void ValidateRobotServerOptions(const RobotServerOptions& options) {
  std::vector<std::string> problems;
  const auto positive = [&](const char* name, double value) {
    if (!(std::isfinite(value) && value > 0.0)) {
      problems.push_back(std::string(name) + " = " + SecondsText(value) +
                         " (must be positive and finite)");
    }
  };
  positive("heartbeat_timeout_s", options.heartbeat_timeout_s);
  positive("poll_period_s", options.poll_period_s);
  positive("wait_step_s", options.wait_step_s);
  positive("max_slice_wall_s", options.max_slice_wall_s);
  if (options.heartbeat_timeout_s > kMaxHeartbeatPeriod_s) {
    problems.push_back("heartbeat_timeout_s = " + SecondsText(options.heartbeat_timeout_s) +
                       " (at most " + SecondsText(kMaxHeartbeatPeriod_s) + ")");
  }
  if (problems.empty()) return;
  std::string text = "robot server options:";
  for (const std::string& p : problems) text += " " + p + ";";
  text.pop_back();
  throw std::invalid_argument(text);
}

struct RobotServer::Impl {
  Impl(Robot& r, const Endpoint& bind, const RobotServerOptions& o)
      : robot(r),
        options((ValidateRobotServerOptions(o), o)),
        socket(context, zmq::socket_type::router, bind, kMaxRequestBytes),
        who(std::string(kName) + " " + socket.endpoint().ToString()) {}

  void Log(const std::string& line) const {
    if (options.log) options.log(line);
  }
  RobotState State() const {
    return {robot.odometry_pose(), robot.bump_mask(), robot.moving(), robot.health()};
  }
  bool IsAttached(std::uint64_t session) const {
    return attachment && attachment->session == session;
  }

  void HandleAll();
  void Handle(const ServerRequest& request);
  void HandleHello(const ServerRequest& request, const Hello& hello);
  void HandleCommand(const ServerRequest& request, const RobotCommand& command);
  void HandleBye(const ServerRequest& request);
  void HandleTruthQuery(const ServerRequest& request);
  std::optional<SimTruth> TruthOrWhyNot(std::string& why_not) const;
  void Refuse(const ServerRequest& request, HalError error, const std::string& why);
  RobotReply Execute(const RobotCommand& command);
  WaitReply SlicedWait(double duration_s, bool until_idle);
  /// The next message off the socket, decoded.
  std::optional<ServerRequest> Receive();
  /// Between the steps of a sliced wait: takes what has arrived into the backlog (handled after
  /// the wait), so the attached client's messages count as signs of life when they come, and
  /// checks the heartbeat. False when the client was detached for a lost heartbeat.
  bool TakeArrivals();
  void CheckHeartbeat();
  void HaltAndDetach(const std::string& why);

  Robot& robot;
  RobotServerOptions options;
  zmq::context_t context;
  ServerSocket socket;
  std::string who;
  std::optional<Attachment> attachment;
  std::optional<LostClient> lost;
  std::deque<ServerRequest> backlog;  ///< taken during a sliced wait, handled after it
  std::atomic<bool> attached_flag{false};
  bool logged_not_simulated = false;  ///< "not a simulator" is logged once, then only counted
  struct {
    std::atomic<int> hellos{0}, commands{0}, heartbeats{0}, heartbeat_halts{0}, detaches{0},
        malformed{0}, wrong_version{0}, refused{0}, truth_queries{0};
    std::atomic<double> last_silence_s{0.0};
  } count;
};

void RobotServer::Impl::Refuse(const ServerRequest& request, HalError error,
                               const std::string& why) {
  ++count.refused;
  Log(who + ": refused: " + why);
  Reply(socket, request, ErrorReply{{error, std::string(kName) + ": " + why}});
}

void RobotServer::Impl::HandleHello(const ServerRequest& request, const Hello& hello) {
  ++count.hellos;
  const std::uint64_t session = request.decoded.message.session_id;
  if (hello.role != Role::kRobot) {
    return Refuse(request, HalError::kProtocol, "serves a robot, not a camera");
  }
  if (attachment && attachment->session != session) {
    return Refuse(request, HalError::kDevice,
                  "another client (" + SessionText(attachment->session) +
                      ") is attached; one client drives the robot at a time");
  }
  if (!attachment) {
    Log(who + ": client " + SessionText(session) + " attached");
    attached_flag.store(true);
  }
  attachment = Attachment{session, Clock::now()};
  if (lost && lost->session == session) lost.reset();
  Reply(socket, request, HelloReply{Role::kRobot, robot.clock(), std::nullopt, State()});
}

WaitReply RobotServer::Impl::SlicedWait(double duration_s, bool until_idle) {
  const Clock::time_point wall_end = Clock::now() + Seconds(options.max_slice_wall_s);
  WaitReply reply;
  reply.result = robot.Wait(0.0);  // the backend's clock now (and a bump or fault already there)
  reply.start_time_s = reply.result.end_time_s;
  if (reply.result.outcome != MotionOutcome::kDone) return reply;
  const double target_s = reply.start_time_s + duration_s;
  bool time_up = false;
  for (;;) {
    if (until_idle && !robot.moving()) break;
    const double left_s = target_s - reply.result.end_time_s;
    if (left_s <= 0.0) {
      time_up = true;
      break;
    }
    if (Clock::now() >= wall_end) break;
    if (!TakeArrivals()) {  // the client is gone and the robot halted: end the wait
      reply.result.outcome = MotionOutcome::kFault;
      reply.result.status = {HalError::kDisconnected, "heartbeat lost: the robot was halted"};
      return reply;
    }
    MotionResult step = robot.Wait(std::min(options.wait_step_s, left_s));
    const bool advanced = step.end_time_s > reply.result.end_time_s;
    reply.result = step;
    if (step.outcome != MotionOutcome::kDone) return reply;
    if (!advanced) {  // what is left is less than the backend's step: the time is up
      time_up = true;
      break;
    }
  }
  reply.at_rest = !robot.moving();
  reply.duration_over = time_up;
  return reply;
}

RobotReply RobotServer::Impl::Execute(const RobotCommand& command) {
  RobotReply reply;
  std::visit(
      [&](const auto& c) {
        using C = std::decay_t<decltype(c)>;
        if constexpr (std::is_same_v<C, TranslateCommand>) {
          reply.status = robot.TranslateRelative(c.distance_m);
        } else if constexpr (std::is_same_v<C, RotateCommand>) {
          reply.status = robot.RotateRelative(c.angle_rad);
        } else if constexpr (std::is_same_v<C, TranslateVelocityCommand>) {
          reply.status = robot.SetTranslateVelocity(c.velocity_mps);
        } else if constexpr (std::is_same_v<C, RotateVelocityCommand>) {
          reply.status = robot.SetRotateVelocity(c.velocity_radps);
        } else if constexpr (std::is_same_v<C, HaltCommand>) {
          reply.status = robot.Halt();
        } else if constexpr (std::is_same_v<C, WaitCommand>) {
          reply.wait = SlicedWait(c.duration_s, false);
        } else if constexpr (std::is_same_v<C, WaitSliceCommand>) {
          reply.wait = SlicedWait(c.max_duration_s, true);
        }
      },
      command.command);
  if (reply.wait) reply.status = reply.wait->result.status;
  reply.state = State();
  return reply;
}

void RobotServer::Impl::HandleCommand(const ServerRequest& request, const RobotCommand& command) {
  const std::uint64_t session = request.decoded.message.session_id;
  if (!IsAttached(session)) {
    if (lost && lost->session == session) {
      return Refuse(request, HalError::kDisconnected,
                    "heartbeat lost (no message for " + SecondsText(lost->silence_s) +
                        "): the robot was halted; say hello again");
    }
    return Refuse(request, HalError::kDisconnected, "not attached: say hello first");
  }
  ++count.commands;
  const RobotReply reply = Execute(command);
  if (!reply.status.ok()) Log(who + ": command failed: " + reply.status.message);
  if (reply.wait && reply.wait->result.bump) {
    Log(who + ": bump on switch " + reply.wait->result.bump->switch_name);
  }
  // The command itself was the client's sign of life (the heartbeat may have been lost while it
  // ran: then the client is detached and the reply goes nowhere useful).
  if (attachment) attachment->last_seen = std::max(attachment->last_seen, request.arrived);
  Reply(socket, request, reply);
}

void RobotServer::Impl::HandleBye(const ServerRequest& request) {
  if (!IsAttached(request.decoded.message.session_id)) {
    return Refuse(request, HalError::kDisconnected, "bye from a client that is not attached");
  }
  ++count.detaches;
  RobotReply reply;
  reply.status = robot.Halt();
  reply.state = State();
  attachment.reset();
  attached_flag.store(false);
  Log(who + ": client " + SessionText(request.decoded.message.session_id) +
      " said bye; robot halted");
  Reply(socket, request, reply);
}

std::optional<SimTruth> RobotServer::Impl::TruthOrWhyNot(std::string& why_not) const {
  std::optional<SimTruth> truth;
  try {
    truth = options.sim_truth();
  } catch (const std::exception& e) {
    why_not = std::string("the simulator's ground truth failed: ") + e.what();
    return std::nullopt;
  }
  if (!truth) {
    why_not = "the simulator has no ground truth to give now";
    return std::nullopt;
  }
  if (const std::optional<std::string> problem = SimTruthProblem(*truth)) {
    why_not = "the simulator's ground truth is invalid: " + *problem;
    return std::nullopt;
  }
  return truth;
}

void RobotServer::Impl::HandleTruthQuery(const ServerRequest& request) {
  ++count.truth_queries;  // neither attaches nor touches the attached client's heartbeat
  if (!options.sim_truth) {
    constexpr const char* kNotSimulated = "the served robot is not a simulator: no ground truth";
    ++count.refused;
    if (!logged_not_simulated) {
      Log(who + ": refused a ground-truth query: " + kNotSimulated + " (further ones not logged)");
      logged_not_simulated = true;
    }
    return Reply(socket, request,
                 ErrorReply{{HalError::kDevice, std::string(kName) + ": " + kNotSimulated}});
  }
  std::string why_not;
  std::optional<SimTruth> truth = TruthOrWhyNot(why_not);
  if (!truth) return Refuse(request, HalError::kDevice, why_not);
  Reply(socket, request, SimTruthReply{std::move(*truth)});
}

void RobotServer::Impl::Handle(const ServerRequest& request) {
  const LinkBody& body = request.decoded.message.body;
  if (std::holds_alternative<SimTruthQuery>(body)) return HandleTruthQuery(request);
  if (const auto* hello = std::get_if<Hello>(&body)) return HandleHello(request, *hello);
  if (const auto* command = std::get_if<RobotCommand>(&body)) {
    return HandleCommand(request, *command);
  }
  if (std::holds_alternative<Heartbeat>(body)) {
    if (IsAttached(request.decoded.message.session_id)) {
      ++count.heartbeats;
      attachment->last_seen = std::max(attachment->last_seen, request.arrived);
    }
    return;  // one way: no reply, and none to a session that is not attached
  }
  if (std::holds_alternative<Bye>(body)) return HandleBye(request);
  Refuse(request, HalError::kProtocol,
         "serves robot commands only (hello, commands, heartbeat, ground-truth query)");
}

void RobotServer::Impl::HaltAndDetach(const std::string& why) {
  const HalStatus halted = robot.Halt();
  Log(who + ": " + why + "; robot halted" + (halted.ok() ? "" : " (halt: " + halted.message + ")"));
  attachment.reset();
  attached_flag.store(false);
}

void RobotServer::Impl::CheckHeartbeat() {
  if (!attachment) return;
  const double silence_s = SecondsSince(attachment->last_seen);
  if (silence_s <= options.heartbeat_timeout_s) return;
  ++count.heartbeat_halts;
  count.last_silence_s.store(silence_s);
  lost = LostClient{attachment->session, silence_s};
  char at[48];
  std::snprintf(at, sizeof at, " (at %.3f s on the system clock)", SystemClockNow_s());
  HaltAndDetach("heartbeat lost: no message from client " + SessionText(attachment->session) +
                " for " + SecondsText(silence_s) + at);
}

std::optional<ServerRequest> RobotServer::Impl::Receive() {
  std::optional<RoutedMessage> routed = socket.TryReceive();
  if (!routed) return std::nullopt;
  ServerRequest request{std::move(*routed), {}};
  request.decoded = DecodeMessage(request.routed.payload);
  return request;
}

bool RobotServer::Impl::TakeArrivals() {
  while (backlog.size() < static_cast<std::size_t>(kMaxRequestsPerRound)) {
    std::optional<ServerRequest> request = Receive();
    if (!request) break;
    if (request->decoded.ok() && attachment &&
        request->decoded.message.session_id == attachment->session) {
      attachment->last_seen = std::max(attachment->last_seen, request->arrived);
    }
    backlog.push_back(std::move(*request));
  }
  CheckHeartbeat();
  return attachment.has_value();
}

void RobotServer::Impl::HandleAll() {
  for (int taken = 0; taken < kMaxRequestsPerRound; ++taken) {
    std::optional<ServerRequest> next;
    if (!backlog.empty()) {
      next = std::move(backlog.front());
      backlog.pop_front();
    } else {
      next = Receive();
    }
    if (!next) break;
    ServerRequest& request = *next;
    if (request.decoded.ok()) {
      Handle(request);
    } else {
      ++(request.decoded.error == DecodeError::kWrongVersion ? count.wrong_version
                                                             : count.malformed);
      Log(RefuseUndecodable(socket, request, kName, who));
    }
  }
  CheckHeartbeat();
  // Between requests (the gaps of a sliced wait, a client thinking) the robot's link is kept
  // alive here: the base's own watchdog stops it only when this server stalls.
  if (HalStatus s = robot.Service(); !s.ok()) Log(who + ": robot link: " + s.message);
}

RobotServer::RobotServer(Robot& robot, const Endpoint& bind, const RobotServerOptions& options)
    : impl_(std::make_unique<Impl>(robot, bind, options)) {
  impl_->Log(impl_->who + ": serving; heartbeat timeout " +
             SecondsText(impl_->options.heartbeat_timeout_s));
}

RobotServer::~RobotServer() {
  if (impl_->attachment) impl_->HaltAndDetach("server stopping with a client attached");
}

void RobotServer::Serve(const std::atomic<bool>& stop) {
  ServeUntil({this}, stop, impl_->options.poll_period_s);
}

RobotServerCounters RobotServer::counters() const {
  const auto& c = impl_->count;
  return {c.hellos.load(),          c.commands.load(), c.heartbeats.load(),
          c.heartbeat_halts.load(), c.detaches.load(), c.malformed.load(),
          c.wrong_version.load(),   c.refused.load(),  c.truth_queries.load(),
          c.last_silence_s.load()};
}

bool RobotServer::attached() const { return impl_->attached_flag.load(); }
const Endpoint& RobotServer::endpoint() const { return impl_->socket.endpoint(); }
void RobotServer::HandlePending() { impl_->HandleAll(); }
void* RobotServer::poll_handle() { return impl_->socket.socket().handle(); }

}  // namespace fbn::robot::remote
