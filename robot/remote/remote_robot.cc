#include "robot/remote/remote_robot.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "robot/remote/link_codec.h"
#include "robot/remote/link_socket.h"

namespace fbn::robot::remote {
namespace {

/// How long the destructor waits for the server to acknowledge the bye.
constexpr double kByeTimeout_s = 0.25;
constexpr double kHaltTimeout_s = 0.25;
/// A heartbeat the socket refused is tried again this soon.
constexpr auto kBeatRetry = std::chrono::milliseconds(5);
/// Wait slices in a row that may end with neither rest nor the duration over and no time passed
/// before the server counts as broken (a slice normally passes time or ends the wait).
constexpr int kMaxStalledSlices = 10;

/// A command value checked at the door, as the backends check theirs: finite and within the
/// link's limit.
std::optional<HalStatus> BadValue(const char* what, double value) {
  const std::string name(what);
  if (!std::isfinite(value)) return HalStatus{HalError::kDevice, name + " is not finite"};
  if (std::abs(value) > kMaxCommandMagnitude) {
    return HalStatus{HalError::kDevice, name + " " + std::to_string(value) +
                                            " beyond the link's limit of " +
                                            std::to_string(kMaxCommandMagnitude)};
  }
  return std::nullopt;
}

}  // namespace

struct RemoteRobot::Impl {
  Impl(const Endpoint& server, const LinkOptions& o)
      : options((ValidateLinkOptions(o), o)),
        session(NewSessionId()),
        channel(context, server, Role::kRobot, session) {}
  ~Impl() { StopHeartbeat(); }

  HalStatus Fail(HalError error, const std::string& what) const {
    return {error, channel.endpoint().ToString() + ": " + what};
  }
  HalStatus Attach(double timeout_s, bool first_contact);
  /// One command, attaching first when needed: the reply, or why there is none.
  /// timeout_s < 0: LinkOptions::reply_timeout_s.
  std::optional<RobotReply> Call(const RobotCommand& command, HalStatus& failure,
                                 double timeout_s = -1.0);
  HalStatus Command(const RobotCommand& command, double timeout_s = -1.0);
  MotionResult SlicedWait(double duration_s, bool until_idle);
  MotionResult Interrupted();
  MotionResult LinkFault(const HalStatus& status) const;

  void StartHeartbeat();
  void StopHeartbeat();

  LinkOptions options;
  std::uint64_t session;
  zmq::context_t context;
  ClientChannel channel;
  RobotState state;
  HalClock clock = HalClock::kSystem;
  bool clock_known = false;
  bool attached = false;
  HalStatus status;
  double last_end_time_s = 0.0;  ///< the robot's clock at the end of the last wait slice
  std::atomic<bool> interrupted{false};

  std::atomic<int> heartbeats{0};
  std::mutex heartbeat_mutex;
  std::condition_variable heartbeat_wake;
  bool heartbeat_stop = false;
  std::thread heartbeat;
};

HalStatus RemoteRobot::Impl::Attach(double timeout_s, bool first_contact) {
  Exchange exchange = channel.Request(Hello{Role::kRobot}, timeout_s, first_contact);
  if (!exchange.status.ok()) return status = exchange.status;
  const auto* reply = std::get_if<HelloReply>(&exchange.reply.body);
  if (reply == nullptr || reply->role != Role::kRobot || !reply->state) {
    return status =
               Fail(HalError::kProtocol, "the robot server answered hello with something else");
  }
  if (clock_known && reply->clock != clock) {
    return status =
               Fail(HalError::kProtocol, std::string("the robot server's clock changed from ") +
                                             ToString(clock) + " to " + ToString(reply->clock));
  }
  state = *reply->state;
  clock = reply->clock;
  clock_known = true;
  attached = true;
  return status = {};
}

std::optional<RobotReply> RemoteRobot::Impl::Call(const RobotCommand& command, HalStatus& failure,
                                                  double timeout_s) {
  if (timeout_s < 0.0) timeout_s = options.reply_timeout_s;
  if (!attached) {
    failure = Attach(timeout_s, false);
    if (!failure.ok()) return std::nullopt;
  }
  Exchange exchange = channel.Request(command, timeout_s);
  auto* reply = std::get_if<RobotReply>(&exchange.reply.body);
  if (exchange.status.ok() && reply == nullptr) {
    exchange.status = Fail(HalError::kProtocol, "the robot server answered with something else");
  }
  if (!exchange.status.ok()) {
    attached = false;  // hello again first: the server may have restarted or detached us
    failure = status = exchange.status;
    return std::nullopt;
  }
  state = reply->state;
  status = {};
  failure = {};
  return std::move(*reply);
}

HalStatus RemoteRobot::Impl::Command(const RobotCommand& command, double timeout_s) {
  HalStatus failure;
  const std::optional<RobotReply> reply = Call(command, failure, timeout_s);
  if (!reply) return failure;
  if (!reply->status.ok()) {
    return Fail(reply->status.error, "robot server: " + reply->status.message);
  }
  return {};
}

MotionResult RemoteRobot::Impl::LinkFault(const HalStatus& failure) const {
  MotionResult result;
  result.outcome = MotionOutcome::kFault;
  result.status = failure;
  result.end_time_s = last_end_time_s;
  return result;
}

MotionResult RemoteRobot::Impl::Interrupted() {
  const HalStatus halted = Command(RobotCommand{HaltCommand{}});
  MotionResult result = LinkFault(
      Fail(HalError::kInterrupted, halted.ok() ? "interrupted: the robot was halted"
                                               : "interrupted; halting failed: " + halted.message));
  return result;
}

MotionResult RemoteRobot::Impl::SlicedWait(double duration_s, bool until_idle) {
  if (!std::isfinite(duration_s)) {
    return LinkFault({HalError::kDevice,
                      until_idle ? "wait timeout is not finite" : "wait duration is not finite"});
  }
  duration_s = std::clamp(duration_s, 0.0, kMaxWaitDuration_s);
  std::optional<double> target_s;  // on the robot's clock, known from the first slice
  int stalled = 0;
  for (;;) {
    if (interrupted.exchange(false)) return Interrupted();
    const double ask_s = target_s ? std::max(0.0, *target_s - last_end_time_s) : duration_s;
    RobotCommand command;
    if (until_idle) {
      command.command = WaitSliceCommand{ask_s};
    } else {
      command.command = WaitCommand{ask_s};
    }
    HalStatus failure;
    const std::optional<RobotReply> reply = Call(command, failure);
    if (reply && !reply->wait) {
      failure = Fail(HalError::kProtocol, "the robot server answered a wait without its result");
    }
    if (!reply || !reply->wait) return LinkFault(failure);
    const WaitReply& slice = *reply->wait;
    if (!target_s) target_s = slice.start_time_s + duration_s;
    MotionResult result = slice.result;
    last_end_time_s = result.end_time_s;
    if (result.outcome == MotionOutcome::kFault) {
      result.status = Fail(result.status.error, "robot server: " + result.status.message);
    }
    if (result.outcome != MotionOutcome::kDone) return result;
    if (until_idle && slice.at_rest) return result;
    if (slice.duration_over) {
      if (!until_idle) return result;
      const HalStatus halted = Command(RobotCommand{HaltCommand{}});
      if (!halted.ok()) return LinkFault(halted);
      result.outcome = MotionOutcome::kTimeout;
      return result;
    }
    stalled = result.end_time_s > slice.start_time_s ? 0 : stalled + 1;
    if (stalled >= kMaxStalledSlices) {
      return LinkFault(Fail(HalError::kProtocol, "the robot server's clock did not advance in " +
                                                     std::to_string(kMaxStalledSlices) +
                                                     " wait slices"));
    }
  }
}

void RemoteRobot::Impl::StartHeartbeat() {
  heartbeat = std::thread([this] {
    ClientChannel beat(context, channel.endpoint(), Role::kRobot, session, /*one_way=*/true);
    std::unique_lock<std::mutex> lock(heartbeat_mutex);
    while (!heartbeat_stop) {
      // A beat the socket refused (its connection not yet up, or being re-made) is tried again
      // soon rather than a period later: the server counts silence from the hello.
      const bool sent = beat.SendOneWay(Heartbeat{});
      if (sent) ++heartbeats;
      heartbeat_wake.wait_for(lock, sent ? Seconds(options.heartbeat_period_s) : kBeatRetry,
                              [this] { return heartbeat_stop; });
    }
  });
}

void RemoteRobot::Impl::StopHeartbeat() {
  {
    std::lock_guard<std::mutex> lock(heartbeat_mutex);
    heartbeat_stop = true;
  }
  heartbeat_wake.notify_all();
  if (heartbeat.joinable()) heartbeat.join();
}

RemoteRobot::RemoteRobot(const Endpoint& server, const LinkOptions& options)
    : impl_(std::make_unique<Impl>(server, options)) {
  // The heartbeat's socket connects while the hello is on its way, so the first beat follows
  // the hello closely (beats before it are ignored by the server).
  impl_->StartHeartbeat();
  impl_->Attach(options.connect_timeout_s, true);
}

RemoteRobot::~RemoteRobot() {
  impl_->StopHeartbeat();
  if (impl_->attached) {
    impl_->channel.Request(Bye{}, std::min(impl_->options.reply_timeout_s, kByeTimeout_s));
  }
}

HalStatus RemoteRobot::TranslateRelative(double distance_m) {
  if (auto bad = BadValue("translate distance", distance_m)) return *bad;
  return impl_->Command({TranslateCommand{distance_m}});
}

HalStatus RemoteRobot::RotateRelative(double angle_rad) {
  if (auto bad = BadValue("rotate angle", angle_rad)) return *bad;
  return impl_->Command({RotateCommand{angle_rad}});
}

HalStatus RemoteRobot::SetTranslateVelocity(double velocity_mps) {
  if (auto bad = BadValue("translate velocity", velocity_mps)) return *bad;
  return impl_->Command({TranslateVelocityCommand{velocity_mps}});
}

HalStatus RemoteRobot::SetRotateVelocity(double velocity_radps) {
  if (auto bad = BadValue("rotate velocity", velocity_radps)) return *bad;
  return impl_->Command({RotateVelocityCommand{velocity_radps}});
}

// A halt is urgent: it waits kHaltTimeout_s at most, so a navigator whose robot server died ends
// soon; if the server lives but the halt is lost, the server's heartbeat watchdog halts the robot.
HalStatus RemoteRobot::Halt() {
  return impl_->Command({HaltCommand{}}, std::min(impl_->options.reply_timeout_s, kHaltTimeout_s));
}
MotionResult RemoteRobot::WaitUntilIdle(double timeout_s) {
  return impl_->SlicedWait(timeout_s, true);
}
MotionResult RemoteRobot::Wait(double duration_s) { return impl_->SlicedWait(duration_s, false); }
nav::Pose2 RemoteRobot::odometry_pose() const { return impl_->state.odometry_W; }
std::uint8_t RemoteRobot::bump_mask() const { return impl_->state.bump_mask; }
bool RemoteRobot::moving() const { return impl_->state.moving; }

RobotHealth RemoteRobot::health() const {
  if (!impl_->status.ok()) return {false, impl_->status.message};
  return impl_->state.health;
}

HalClock RemoteRobot::clock() const { return impl_->clock; }
void RemoteRobot::Interrupt() noexcept { impl_->interrupted.store(true); }
const HalStatus& RemoteRobot::status() const { return impl_->status; }
const Endpoint& RemoteRobot::endpoint() const { return impl_->channel.endpoint(); }
ChannelCounters RemoteRobot::counters() const { return impl_->channel.counters(); }
int RemoteRobot::heartbeats_sent() const { return impl_->heartbeats.load(); }

}  // namespace fbn::robot::remote
