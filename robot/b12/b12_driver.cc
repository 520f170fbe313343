#include "robot/b12/b12_driver.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <utility>
#include <variant>

#include "nav/bump_switches.h"
#include "robot/b12/b12_protocol.h"
#include "robot/b12/serial_port.h"

namespace fbn::robot {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kTicksPerSecond = 256.0;
constexpr std::uint32_t kReportItems = 0xA0A7A;  ///< CLK BBS BPX BPY TPH TVE TSF RVE RSF
constexpr std::uint16_t kNoBumps = 0xFFFF;
constexpr std::uint16_t kStatusBusy = 0x01;  ///< see b12_emulator.h: unverified on hardware
constexpr std::uint8_t kBumpBits = 0x3F;     ///< six switches
constexpr int kMaxFence = 0xFF;              ///< UM takes 8 bits
/// The watchdog is re-armed when this fraction of its period has passed.
constexpr double kWatchdogRefreshFraction = 0.25;
/// After a silence of this fraction of the period the watchdog may have fired (the WD on its way
/// arrives late): the driver re-arms it and waits for a fence before the next command, so a
/// `%WDT` of a base at rest is told from one that stopped a motion.
constexpr double kWatchdogLapseFraction = 0.75;
/// Longest single wait on the line inside a loop, so the watchdog is fed in time.
constexpr auto kPumpSlice = std::chrono::milliseconds(20);
/// After a timeout or bump the driver waits this long for the axes to come to rest.
constexpr double kHaltSettle_s = 5.0;
constexpr std::string_view kWatchdogMessage = "WDT";
/// Line lengths (without the prompt): report items "TAG HHHH", CLK "CLK HHHHHHHH" [S2]; the
/// encoder replies "TW HHHHHHHH" (emulator convention, docs/b12.md "not verified").
constexpr std::size_t kReportItemLength = 8;
constexpr std::size_t kClockItemLength = 12;
constexpr std::size_t kEncoderReplyLength = 11;
/// Longest the halt after a detected fault may wait for the line to take it.
constexpr auto kFaultHaltWrite = std::chrono::milliseconds(100);
/// How much of a damaged line a fault message quotes.
constexpr std::size_t kQuotedLineLength = 24;

Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

/// A report the driver can act on: it carries every motion item it asked for.
bool Complete(const b12::StatusReport& r) {
  return r.bumps && r.translate_velocity && r.translate_status && r.rotate_velocity &&
         r.rotate_status;
}

/// The line as a person can read it: control and non-ASCII bytes as '?'.
std::string Printable(std::string_view text) {
  std::string out(text.substr(0, kQuotedLineLength));
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7E) c = '?';
  }
  return out;
}

std::string Fixed(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f", value);
  return buffer;
}

int LowestClosedSwitch(std::uint8_t closed) {
  for (int i = 0; i < 8; ++i) {
    if ((closed & (1u << i)) != 0) return i;
  }
  return 0;
}

}  // namespace

struct B12Robot::Impl {
  Impl(std::string path, const B12RobotOptions& opts, const B12LineChecks& line_checks)
      : device(std::move(path)), options(opts), checks(line_checks), pose(opts.start_W) {
    const std::string problems = ValidateB12Config(opts.config);
    if (!problems.empty()) throw std::invalid_argument("B12 config: " + problems);
    const B12LineChecks& c = line_checks;
    if (!(std::isfinite(c.report_timeout_s) && c.report_timeout_s > opts.config.report_period_s) ||
        c.max_bad_lines < 1 || c.bad_line_window < c.max_bad_lines) {
      throw std::invalid_argument(
          "B12 line checks: report_timeout_s " + std::to_string(c.report_timeout_s) +
          ", bad_line_window " + std::to_string(c.bad_line_window) + ", max_bad_lines " +
          std::to_string(c.max_bad_lines) +
          ": need report_timeout_s > report_period_s and 1 <= max_bad_lines <= bad_line_window");
    }
    backoff_s = opts.config.reconnect_backoff_initial_s;
    translate_velocity_mps = opts.config.max_translate_velocity_mps;
    rotate_velocity_radps = opts.config.max_rotate_velocity_radps;
  }

  double CountsPerRad() const {
    return options.config.rotate_counts_per_rev / (2.0 * std::numbers::pi);
  }
  std::uint32_t Ticks(double s) const {
    return static_cast<std::uint32_t>(std::clamp(std::round(s * kTicksPerSecond), 1.0, 65535.0));
  }

  // ---- the line ----
  HalStatus Fail(HalStatus status) {
    // Attempt a halt, then drop the line; later calls reconnect.
    B12FaultEvent event;
    event.detected_at = Clock::now();
    event.status = status;
    if (port.is_open()) {
      event.halt_sent =
          port.WriteAll(b12::FormatCommand("TH") + b12::FormatCommand("RH"), kFaultHaltWrite).ok();
      event.halt_sent_at = Clock::now();
    }
    if (connected && !connecting) faults.push_back(event);
    motion_pending = false;  // halted above, or by the base's watchdog on a lost line
    port.Close();
    connected = false;
    last_error = status;
    next_attempt = Clock::now() + Seconds(backoff_s);
    backoff_s = std::min(2.0 * backoff_s, options.config.reconnect_backoff_max_s);
    return status;
  }

  HalStatus Send(const std::string& bytes) {
    if (!port.is_open()) return {HalError::kDisconnected, "serial line not open"};
    HalStatus status = port.WriteAll(bytes);
    if (!status.ok()) return Fail(status);
    return {};
  }
  HalStatus Command(std::string_view mnemonic) { return Send(b12::FormatCommand(mnemonic)); }
  HalStatus Command(std::string_view mnemonic, std::uint32_t value) {
    const std::optional<std::string> text = b12::FormatCommand(mnemonic, value);
    if (!text) {
      return {HalError::kDevice, std::string(mnemonic) + " argument " + std::to_string(value) +
                                     " does not fit its width"};
    }
    return Send(*text);
  }

  /// Re-arms WD when due.
  HalStatus KeepAlive() {
    const auto now = Clock::now();
    if (now - last_watchdog <
        Seconds(kWatchdogRefreshFraction * options.config.watchdog_period_s)) {
      return {};
    }
    last_watchdog = now;
    return Command("WD", Ticks(options.config.watchdog_period_s));
  }

  /// After a silence in which the watchdog may have fired (kWatchdogLapseFraction of its
  /// period): re-arms it with a fence and digests what the base sent meanwhile. A `%WDT` of a
  /// base that was at rest (the navigation loop thinking between moves) stopped nothing and is
  /// only counted; one of a base that was moving stays pending, and Run reports it as a fault.
  HalStatus RearmAfterSilence() {
    if (Clock::now() - last_watchdog <
        Seconds(kWatchdogLapseFraction * options.config.watchdog_period_s)) {
      return KeepAlive();
    }
    return RearmBehindFence();
  }

  /// Re-arms WD, then waits for a fence: the base handles the line in order, so a `%WDT` read
  /// before the fence's echo fired before the WD arrived; counted as idle when no relative move
  /// was outstanding.
  HalStatus RearmBehindFence() {
    const bool was_at_rest = !motion_pending;
    last_watchdog = Clock::now();
    if (HalStatus s = Command("WD", Ticks(options.config.watchdog_period_s)); !s.ok()) return s;
    if (HalStatus s = Fence(); !s.ok()) return s;
    if (HalStatus s = AwaitFence(); !s.ok()) return s;
    if (was_at_rest) {
      idle_watchdog_messages += watchdog_messages - watchdog_messages_seen;
      watchdog_messages_seen = watchdog_messages;
    }
    return {};
  }

  /// Reads what the line has (waiting up to timeout), digests every complete line and checks
  /// the line's health (B12LineChecks); a sick line is a fault (Fail).
  HalStatus Pump(Clock::duration timeout) {
    if (!port.is_open()) return {HalError::kDisconnected, "serial line not open"};
    const SerialRead read = port.Read(timeout);
    if (!read.status.ok() && read.status.error != HalError::kTimeout) return Fail(read.status);
    splitter.Feed(read.bytes);
    while (std::optional<b12::LineSplitter::Line> line = splitter.Next()) {
      const bool good = !line->overflowed && DigestLine(line->text);
      recent_bad.push_back(!good);
      bad_in_window += good ? 0 : 1;
      if (!good) last_bad_line = line->text;
      while (static_cast<int>(recent_bad.size()) > checks.bad_line_window) {
        bad_in_window -= recent_bad.front() ? 1 : 0;
        recent_bad.pop_front();
      }
    }
    return CheckLine();
  }

  HalStatus CheckLine() {
    if (bad_in_window >= checks.max_bad_lines) {
      const std::string what =
          std::to_string(bad_in_window) + " of the last " + std::to_string(recent_bad.size()) +
          " lines from the base were garbled (last: '" + Printable(last_bad_line) + "')";
      ClearLineWindow();
      return Fail({HalError::kProtocol, what});
    }
    if (connecting) return {};  // connecting has its own reply timeout
    const auto now = Clock::now();
    if (now - last_report_at > Seconds(checks.report_timeout_s)) {
      return Fail({HalError::kTimeout,
                   "no complete status report for " + Fixed(checks.report_timeout_s) + " s"});
    }
    if (!fence_passed && now - fence_sent_at > Seconds(options.config.reply_timeout_s)) {
      return Fail({HalError::kTimeout,
                   FenceMissing() + " within " + Fixed(options.config.reply_timeout_s) + " s"});
    }
    return {};
  }

  void ClearLineWindow() {
    recent_bad.clear();
    bad_in_window = 0;
  }

  /// Digests one line; false if it is damaged.
  bool DigestLine(std::string_view text) {
    // Prompts pile up when commands go back to back ("***TW 0"): ParseLine drops one.
    const std::size_t stars = std::min(text.find_first_not_of('*'), text.size());
    const b12::Reply reply = b12::ParseLine(text.substr(stars > 0 ? stars - 1 : 0));
    if (std::holds_alternative<b12::Prompt>(reply)) return true;
    if (const auto* message = std::get_if<b12::BaseMessage>(&reply)) {
      if (message->text.starts_with(kWatchdogMessage)) ++watchdog_messages;
      return true;
    }
    if (const auto* item = std::get_if<b12::TaggedValue>(&reply)) {
      return Digest(*item, text.size() - stars);
    }
    return false;
  }

  /// Digests a "TAG HEX" line of `length` characters; false for an unknown tag or a wrong width
  /// (a dropped or inserted digit must not become a wrong value).
  bool Digest(const b12::TaggedValue& item, std::size_t length) {
    if (b12::IsReportTag(item.tag)) {
      if (length != (item.tag == "CLK" ? kClockItemLength : kReportItemLength)) return false;
      if (std::optional<b12::StatusReport> report = assembler.Add(item)) OnReport(*report);
    } else if (item.tag == "TW" || item.tag == "RW") {
      if (length != kEncoderReplyLength) return false;
      if (item.tag == "TW") {
        pending_tw = item.value;
      } else {
        OnEncoders(pending_tw.value_or(last_tw.value_or(0)), item.value);
        pending_tw.reset();
        ++encoder_replies;
      }
    } else if (item.tag == "UM") {
      if (static_cast<int>(item.value) == fence) fence_passed = true;
    } else {
      return false;
    }
    return true;
  }

  void OnEncoders(std::uint32_t tw, std::uint32_t rw) {
    if (!last_tw || !last_rw) {
      last_tw = tw;
      last_rw = rw;
      return;
    }
    const double ds_m = static_cast<double>(static_cast<std::int32_t>(tw - *last_tw)) /
                        options.config.translate_counts_per_m;
    // The base counts clockwise positive; REP-103 is counter-clockwise.
    const double dyaw_rad =
        -static_cast<double>(static_cast<std::int32_t>(rw - *last_rw)) / CountsPerRad();
    const double mid = pose.yaw_rad + 0.5 * dyaw_rad;
    pose.x_m += ds_m * std::cos(mid);
    pose.y_m += ds_m * std::sin(mid);
    pose.yaw_rad = std::remainder(pose.yaw_rad + dyaw_rad, 2.0 * std::numbers::pi);
    last_tw = tw;
    last_rw = rw;
  }

  void OnReport(const b12::StatusReport& report) {
    if (!Complete(report)) {
      ++incomplete_reports;
      return;
    }
    ++reports;
    last_report_at = Clock::now();
    const std::uint16_t bbs = report.bumps.value_or(kNoBumps);
    closed_switches = static_cast<std::uint8_t>(~bbs & kBumpBits);
    if (closed_switches != 0) pending_bumps |= closed_switches;
    if (!fence_passed) return;
    const bool translate_rest = report.translate_velocity.value_or(0) == 0 &&
                                (report.translate_status.value_or(0) & kStatusBusy) == 0;
    const bool rotate_rest = report.rotate_velocity.value_or(0) == 0 &&
                             (report.rotate_status.value_or(0) & kStatusBusy) == 0;
    at_rest = translate_rest && rotate_rest;
    fresh_report = true;
  }

  /// Sends UM n; reports count for rest only after its echo.
  HalStatus Fence() {
    fence = fence % kMaxFence + 1;
    fence_passed = false;
    at_rest = false;
    fence_sent_at = Clock::now();
    return Command("UM", static_cast<std::uint32_t>(fence));
  }

  /// Queries TW and RW and waits for the answer (reply_timeout_s).
  HalStatus ReadEncoders() {
    const int before = encoder_replies;
    HalStatus status = Send(b12::FormatCommand("TW") + b12::FormatCommand("RW"));
    if (!status.ok()) return status;
    return Await([&] { return encoder_replies != before; }, "no TW/RW reply");
  }

  /// Waits for the echo of the last fence (reply_timeout_s).
  HalStatus AwaitFence() {
    return Await([&] { return fence_passed; }, FenceMissing());
  }
  std::string FenceMissing() const { return "UM " + std::to_string(fence) + " not echoed"; }

  /// Pumps the line until done() or reply_timeout_s (then a kTimeout fault "what within T s").
  HalStatus Await(const std::function<bool()>& done, const std::string& what) {
    const auto deadline = Clock::now() + Seconds(options.config.reply_timeout_s);
    while (!done()) {
      if (Clock::now() >= deadline) {
        return Fail(
            {HalError::kTimeout, what + " within " + Fixed(options.config.reply_timeout_s) + " s"});
      }
      if (HalStatus s = KeepAlive(); !s.ok()) return s;
      if (HalStatus s = Pump(kPumpSlice); !s.ok()) return s;
    }
    return {};
  }

  /// The start-up sequence, logged as a B12ConnectAttempt.
  HalStatus ConnectNow() {
    connecting = true;
    const auto at = Clock::now();
    HalStatus status = StartUp();
    connecting = false;
    attempts.push_back({at, status});
    return status;
  }

  HalStatus StartUp() {
    HalStatus status = port.Open(device, options.config.baud);
    if (!status.ok()) return Fail(status);
    splitter.Clear();
    ClearLineWindow();
    assembler = b12::ReportAssembler();
    // The encoder baselines survive a reconnection: the base's counters run on, so motion during
    // the outage (coasting to the watchdog's halt) still reaches the odometry.
    pending_tw.reset();
    connected = true;
    const B12Config& c = options.config;
    std::string setup = b12::FormatCommand("HD");
    auto add = [&](std::string_view m, double v) {
      setup +=
          b12::FormatCommand(m, static_cast<std::uint32_t>(std::clamp(std::round(v), 0.0, 65535.0)))
              .value();
    };
    add("TV", translate_velocity_mps * c.translate_counts_per_m);
    add("TA", c.max_translate_acceleration_mps2 * c.translate_counts_per_m);
    add("RV", rotate_velocity_radps * CountsPerRad());
    add("RA", c.max_rotate_acceleration_radps2 * CountsPerRad());
    setup += b12::FormatCommand("SD", kReportItems).value();
    add("SP", Ticks(c.report_period_s));
    add("WD", Ticks(c.watchdog_period_s));
    last_watchdog = Clock::now();
    if (HalStatus s = Send(setup); !s.ok()) return s;
    // A fence of its own: one sent before a lost line will never be echoed. Its echo also tells
    // this session's answers from bytes still on the line from before (a reply held back).
    if (HalStatus s = Fence(); !s.ok()) return s;
    if (HalStatus s = AwaitFence(); !s.ok()) return s;
    if (HalStatus s = ReadEncoders(); !s.ok()) return s;
    backoff_s = c.reconnect_backoff_initial_s;
    last_error = {};
    last_report_at = Clock::now();
    return {};
  }

  /// Reconnects if the line is down and the backoff has passed.
  HalStatus EnsureConnected() {
    if (connected) return RearmAfterSilence();
    if (Clock::now() < next_attempt) {
      return {HalError::kDisconnected, "line down (" + last_error.message + "); retrying"};
    }
    return ConnectNow();
  }

  /// Halts and waits (briefly) for rest; best effort.
  void HaltAndSettle() {
    if (!Command("TH").ok() || !Command("RH").ok() || !Fence().ok()) return;
    const auto deadline = Clock::now() + Seconds(kHaltSettle_s);
    while (!(fence_passed && at_rest) && Clock::now() < deadline) {
      if (!KeepAlive().ok() || !Pump(kPumpSlice).ok()) return;
    }
    (void)ReadEncoders();
  }

  MotionResult Faulted(const HalStatus& status) {
    MotionResult result;
    result.outcome = MotionOutcome::kFault;
    result.status = status;
    return result;
  }

  MotionResult Bumped() {
    const int index = LowestClosedSwitch(pending_bumps);
    pending_bumps = 0;
    motion_pending = false;
    HaltAndSettle();
    MotionResult result;
    result.outcome = MotionOutcome::kBumped;
    result.bump =
        BumpReport{index,
                   index < nav::kBumpSwitchCount
                       ? std::string(nav::kBumpSwitchNames[static_cast<std::size_t>(index)])
                       : "unknown",
                   SystemClockNow_s()};
    return result;
  }

  /// The loop of WaitUntilIdle (until_rest) and Wait (!until_rest).
  MotionResult Run(double duration_s, bool until_rest) {
    if (HalStatus s = EnsureConnected(); !s.ok()) return Faulted(s);
    const auto deadline = Clock::now() + Seconds(std::max(0.0, duration_s));
    while (true) {
      if (interrupted.exchange(false)) {
        HaltAndSettle();
        motion_pending = false;
        return Faulted({HalError::kInterrupted, "interrupted: the base was halted"});
      }
      if (pending_bumps != 0) return Bumped();
      if (watchdog_messages != watchdog_messages_seen) {
        watchdog_messages_seen = watchdog_messages;
        motion_pending = false;
        return Faulted({HalError::kDevice, "the base's watchdog stopped the motors (%WDT)"});
      }
      if (until_rest && fence_passed && at_rest) {
        motion_pending = false;
        if (HalStatus s = ReadEncoders(); !s.ok()) return Faulted(s);
        return {};
      }
      const auto now = Clock::now();
      if (now >= deadline) {
        if (!until_rest) {
          if (HalStatus s = ReadEncoders(); !s.ok()) return Faulted(s);
          return {};
        }
        HaltAndSettle();
        motion_pending = false;
        MotionResult result;
        result.outcome = MotionOutcome::kTimeout;
        return result;
      }
      if (HalStatus s = KeepAlive(); !s.ok()) return Faulted(s);
      if (HalStatus s = Pump(std::min<Clock::duration>(kPumpSlice, deadline - now)); !s.ok()) {
        return Faulted(s);
      }
      if (fresh_report) {
        fresh_report = false;
        // Odometry while moving: one query per report.
        if (HalStatus s = Send(b12::FormatCommand("TW") + b12::FormatCommand("RW")); !s.ok()) {
          return Faulted(s);
        }
      }
    }
  }

  HalStatus Motion(std::string_view positive, std::string_view negative, double counts) {
    // A move from rest starts behind a fence, however short the silence before it: a host late
    // by a few tens of milliseconds lets the resting base's watchdog fire with the WD on its
    // way, and that `%WDT` stopped nothing. (Connecting fences too.)
    const bool fence_first = connected && !motion_pending;
    if (HalStatus s = fence_first ? RearmBehindFence() : EnsureConnected(); !s.ok()) return s;
    const double magnitude = std::round(std::abs(counts));
    if (magnitude > 4294967295.0) return {HalError::kDevice, "relative move too long"};
    if (HalStatus s =
            Command(counts < 0 ? negative : positive, static_cast<std::uint32_t>(magnitude));
        !s.ok()) {
      return s;
    }
    motion_pending = true;
    return Fence();
  }

  std::string device;
  B12RobotOptions options;
  B12LineChecks checks;
  SerialPort port;
  b12::LineSplitter splitter;
  b12::ReportAssembler assembler;
  bool connected = false;
  bool connecting = false;  ///< inside ConnectNow: failures are failed attempts, not faults
  std::vector<B12FaultEvent> faults;
  std::vector<B12ConnectAttempt> attempts;
  std::deque<bool> recent_bad;  ///< the last lines from the base, true = damaged
  int bad_in_window = 0;
  std::atomic<bool> interrupted{false};  ///< Interrupt() asked the wait to halt and return
  std::string last_bad_line;
  Clock::time_point last_report_at{};
  Clock::time_point fence_sent_at{};
  int incomplete_reports = 0;
  HalStatus last_error{HalError::kDisconnected, "not connected yet"};
  Clock::time_point next_attempt{};
  Clock::time_point last_watchdog{};
  double backoff_s = 0.1;
  double translate_velocity_mps = 0.0;
  double rotate_velocity_radps = 0.0;

  nav::Pose2 pose;
  std::optional<std::uint32_t> pending_tw;
  std::optional<std::uint32_t> last_tw;
  std::optional<std::uint32_t> last_rw;
  int encoder_replies = 0;

  int fence = 0;
  bool fence_passed = true;
  bool at_rest = true;
  bool fresh_report = false;
  /// A relative move was sent and no wait has seen it end (at rest, bump, timeout, fault).
  bool motion_pending = false;
  std::uint8_t closed_switches = 0;
  std::uint8_t pending_bumps = 0;
  int reports = 0;
  int watchdog_messages = 0;
  int watchdog_messages_seen = 0;  ///< the ones already reported as a fault or found idle
  int idle_watchdog_messages = 0;  ///< the ones that came while the base was at rest
};

B12Robot::B12Robot(std::string device_path, const B12RobotOptions& options,
                   const B12LineChecks& checks)
    : impl_(std::make_unique<Impl>(std::move(device_path), options, checks)) {
  (void)impl_->ConnectNow();
}

B12Robot::~B12Robot() {
  if (impl_->connected) {
    (void)impl_->Command("TH");
    (void)impl_->Command("RH");
  }
}

HalStatus B12Robot::Connect() { return impl_->ConnectNow(); }

HalStatus B12Robot::TranslateRelative(double distance_m) {
  if (!std::isfinite(distance_m)) return {HalError::kDevice, "translate distance is not finite"};
  return impl_->Motion("T>", "T<", distance_m * impl_->options.config.translate_counts_per_m);
}

HalStatus B12Robot::RotateRelative(double angle_rad) {
  if (!std::isfinite(angle_rad)) return {HalError::kDevice, "rotate angle is not finite"};
  // CCW (REP-103) positive → the base's R< (R> turns clockwise).
  return impl_->Motion("R<", "R>", angle_rad * impl_->CountsPerRad());
}

HalStatus B12Robot::SetTranslateVelocity(double velocity_mps) {
  if (!std::isfinite(velocity_mps)) return {HalError::kDevice, "translate velocity is not finite"};
  impl_->translate_velocity_mps =
      std::clamp(velocity_mps, 0.0, impl_->options.config.max_translate_velocity_mps);
  if (HalStatus s = impl_->EnsureConnected(); !s.ok()) return s;
  return impl_->Command(
      "TV", static_cast<std::uint32_t>(std::round(impl_->translate_velocity_mps *
                                                  impl_->options.config.translate_counts_per_m)));
}

HalStatus B12Robot::SetRotateVelocity(double velocity_radps) {
  if (!std::isfinite(velocity_radps)) return {HalError::kDevice, "rotate velocity is not finite"};
  impl_->rotate_velocity_radps =
      std::clamp(velocity_radps, 0.0, impl_->options.config.max_rotate_velocity_radps);
  if (HalStatus s = impl_->EnsureConnected(); !s.ok()) return s;
  return impl_->Command("RV", static_cast<std::uint32_t>(std::round(impl_->rotate_velocity_radps *
                                                                    impl_->CountsPerRad())));
}

HalStatus B12Robot::Halt() {
  if (HalStatus s = impl_->EnsureConnected(); !s.ok()) return s;
  if (HalStatus s = impl_->Command("TH"); !s.ok()) return s;
  if (HalStatus s = impl_->Command("RH"); !s.ok()) return s;
  return impl_->Fence();
}

MotionResult B12Robot::WaitUntilIdle(double timeout_s) {
  MotionResult result = impl_->Run(timeout_s, true);
  result.end_time_s = SystemClockNow_s();
  return result;
}
MotionResult B12Robot::Wait(double duration_s) {
  MotionResult result = impl_->Run(duration_s, false);
  result.end_time_s = SystemClockNow_s();
  return result;
}
HalStatus B12Robot::Service() {
  if (!impl_->connected) return {};
  if (HalStatus s = impl_->KeepAlive(); !s.ok()) return s;
  return impl_->Pump(Clock::duration::zero());
}
HalClock B12Robot::clock() const { return HalClock::kSystem; }
void B12Robot::Interrupt() noexcept { impl_->interrupted.store(true); }
nav::Pose2 B12Robot::odometry_pose() const { return impl_->pose; }
std::uint8_t B12Robot::bump_mask() const { return impl_->closed_switches; }
bool B12Robot::moving() const { return !(impl_->fence_passed && impl_->at_rest); }

RobotHealth B12Robot::health() const {
  if (impl_->connected) return {true, "RWI B12 on " + impl_->device};
  return {false, impl_->device + ": " + impl_->last_error.message};
}

int B12Robot::reports_received() const { return impl_->reports; }
int B12Robot::reports_rejected() const {
  return impl_->assembler.rejected() + impl_->incomplete_reports;
}
int B12Robot::watchdog_messages() const { return impl_->watchdog_messages; }
int B12Robot::idle_watchdog_messages() const { return impl_->idle_watchdog_messages; }
const std::vector<B12FaultEvent>& B12Robot::fault_events() const { return impl_->faults; }
const std::vector<B12ConnectAttempt>& B12Robot::connect_attempts() const { return impl_->attempts; }

}  // namespace fbn::robot
