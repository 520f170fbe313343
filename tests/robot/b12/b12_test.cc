// The B12 driver through a real tty: driver → pty → emulator → simulated B12. The same motion
// script ends where the simulator backend ends; the bytes on the line follow the language; the
// base's watchdog halts a silent host; a bump reaches the driver through the status report.
#include "robot/b12/b12_driver.h"

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <regex>
#include <thread>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "robot/b12/b12_config.h"
#include "robot/b12/b12_protocol.h"
#include "robot/b12_emulator/b12_emulator.h"
#include "robot/hal/drive.h"
#include "robot/sim_backend/sim_backend.h"
#include "sim/motion_script.h"
#include "tests/robot/b12/b12_test_support.h"

namespace fbn::robot {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kSamePose_m = 1e-3;                             // the issue's bound: 1 mm
constexpr double kSameYaw_rad = 0.1 * std::numbers::pi / 180.0;  // and 0.1°
/// Slack on top of the watchdog period for the emulator's loop (2 ms poll) on a loaded machine.
constexpr double kWatchdogSlack_s = 0.15;
constexpr double kStepTimeout_s = 30.0;
constexpr double kBumpTolerance_m = 5e-3;
constexpr double kSlowReply_s = 2.0;  // the issue's fault: replies 2 s late

using test::AngleDiff;
using test::TruthOf;

sim::Scene OpenFloor() { return test::B12OpenFloor(); }

/// An emulated base on a pty, started, with this configuration.
std::unique_ptr<B12Emulator> StartedEmulator(const sim::Scene& scene, const B12Config& config) {
  B12EmulatorOptions options;
  options.config = config;
  auto emulator = std::make_unique<B12Emulator>(scene, options);
  emulator->Start();
  return emulator;
}

/// Every host line is a known mnemonic, optionally a space and upper-case hex that fits its
/// width, and ends in CR.
void ExpectHostBytesFollowTheLanguage(const std::string& bytes) {
  ASSERT_FALSE(bytes.empty());
  EXPECT_EQ(bytes.back(), '\r');
  const std::regex line_form(R"(^(..)(?: ([0-9A-F]{1,8}))?$)");
  std::size_t begin = 0;
  int lines = 0;
  while (begin < bytes.size()) {
    const std::size_t end = bytes.find('\r', begin);
    ASSERT_NE(end, std::string::npos) << "unterminated host line at byte " << begin;
    const std::string line = bytes.substr(begin, end - begin);
    begin = end + 1;
    ++lines;
    std::smatch m;
    ASSERT_TRUE(std::regex_match(line, m, line_form)) << "host line '" << line << "'";
    const std::optional<int> bits = b12::ArgumentBits(m[1].str());
    ASSERT_TRUE(bits.has_value()) << "unknown mnemonic in '" << line << "'";
    if (m[2].matched) {
      ASSERT_GT(*bits, 0) << "argument to a mnemonic without one: '" << line << "'";
      const unsigned long long v = std::stoull(m[2].str(), nullptr, 16);
      EXPECT_LT(v, 1ull << *bits) << "'" << line << "' exceeds " << *bits << " bits";
      EXPECT_TRUE(m[2].str().size() == 1 || m[2].str()[0] != '0')
          << "padded argument in '" << line << "'";
    } else {
      EXPECT_EQ(*bits, 0) << "missing argument in '" << line << "'";
    }
  }
  EXPECT_GT(lines, 0);
}

TEST(B12, ScriptThroughThePtyEndsWhereTheSimulatorBackendEnds) {
  const sim::Scene scene = OpenFloor();
  const std::vector<sim::MotionStep> steps =
      sim::ParseMotionScript("translate 0.5; rotate 90deg; translate 0.3");

  SimBackend backend(scene);
  for (const DriveStepResult& r : DriveScript(backend.robot(), steps)) {
    ASSERT_EQ(r.result.outcome, MotionOutcome::kDone);
  }
  const nav::Pose2 via_sim = backend.world().ground_truth_pose();

  B12Emulator emulator(scene, {});
  emulator.Start();
  B12Robot robot(emulator.slave_path(), {B12Config{}, scene.robot.start});
  ASSERT_TRUE(robot.health().connected) << robot.health().detail;
  const std::vector<DriveStepResult> results = DriveScript(robot, steps, {kStepTimeout_s});
  ASSERT_EQ(results.size(), steps.size());
  for (const DriveStepResult& r : results) {
    ASSERT_EQ(r.result.outcome, MotionOutcome::kDone) << r.result.status.message;
  }
  const nav::Pose2 via_pty = TruthOf(emulator);
  const double dpos_m = std::hypot(via_pty.x_m - via_sim.x_m, via_pty.y_m - via_sim.y_m);
  const double dyaw_rad = std::abs(AngleDiff(via_pty.yaw_rad, via_sim.yaw_rad));
  std::printf("pose difference sim vs pty: %.3g m, %.3g deg\n", dpos_m,
              dyaw_rad * 180.0 / std::numbers::pi);
  EXPECT_LE(dpos_m, kSamePose_m);
  EXPECT_LE(dyaw_rad, kSameYaw_rad);

  // The driver's odometry (TW/RW) agrees with the truth (no odometry noise in this scene).
  const nav::Pose2 odo = robot.odometry_pose();
  EXPECT_LE(std::hypot(odo.x_m - via_pty.x_m, odo.y_m - via_pty.y_m), kSamePose_m);
  EXPECT_LE(std::abs(AngleDiff(odo.yaw_rad, via_pty.yaw_rad)), kSameYaw_rad);
  EXPECT_FALSE(robot.moving());
  EXPECT_GT(robot.reports_received(), 0);
  EXPECT_EQ(robot.reports_rejected(), 0);

  emulator.Stop();
  ASSERT_EQ(emulator.counters().log_entries_discarded, 0) << "the log must hold the whole session";
  ExpectHostBytesFollowTheLanguage(emulator.host_bytes());
  EXPECT_EQ(emulator.rejected_commands(), 0);
  const std::string host = emulator.host_bytes();
  EXPECT_EQ(host.rfind("HD\r", 0), 0u) << "the driver starts with half duplex";
  EXPECT_NE(host.find("SD A0A7A\r"), std::string::npos);
  EXPECT_NE(host.find("T> 1900\r"), std::string::npos) << "0.5 m = 6400 = 0x1900 counts";
  EXPECT_NE(host.find("R< 100\r"), std::string::npos) << "90° CCW = R< 256 counts";
  EXPECT_NE(host.find("T> F00\r"), std::string::npos) << "0.3 m = 3840 = 0xF00 counts";
}

TEST(B12, SilentHostIsHaltedByTheBaseWatchdogWithinItsPeriod) {
  sim::Scene scene = OpenFloor();
  scene.robot.start = {-3.0, 0.0, 0.0};
  const B12Config config;  // the default watchdog, robot/b12/b12.yaml's
  const std::unique_ptr<B12Emulator> emulator = StartedEmulator(scene, config);
  B12Robot robot(emulator->slave_path(), {config, scene.robot.start});
  ASSERT_TRUE(robot.health().connected) << robot.health().detail;
  ASSERT_TRUE(robot.TranslateRelative(5.0).ok());
  // The host falls silent: no call into the driver, so nobody re-arms WD.
  const auto deadline = Clock::now() + std::chrono::seconds(5);
  while (emulator->watchdog_firings_s().empty() && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const std::vector<double> fired = emulator->watchdog_firings_s();
  ASSERT_EQ(fired.size(), 1u) << "the watchdog did not fire";
  const double silent_s = fired[0] - emulator->last_watchdog_refresh_s();
  // WD carries the period in 1/256 s: 0.15 s is sent as 38 ticks.
  const double period_s = std::round(config.watchdog_period_s * 256.0) / 256.0;
  std::printf("watchdog fired %.3f s after the last WD (period %.3f s)\n", silent_s, period_s);
  EXPECT_GE(silent_s, period_s);
  EXPECT_LE(silent_s, period_s + kWatchdogSlack_s);
  // Halted: the base decelerates to rest at its acceleration limit.
  const auto fired_at = Clock::now();
  bool idle = false;
  while (!idle && Clock::now() < fired_at + std::chrono::seconds(5)) {
    emulator->WithWorld([&](sim::World& w) { idle = w.idle(); });
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const double stop_s = std::chrono::duration<double>(Clock::now() - fired_at).count();
  const double braking_s = scene.robot.limits.max_translate_velocity_mps /
                           scene.robot.limits.translate_acceleration_mps2;
  std::printf("at rest %.3f s after the watchdog fired (braking from full speed: %.3f s)\n", stop_s,
              braking_s);
  EXPECT_TRUE(idle);
  EXPECT_LE(stop_s, braking_s + kWatchdogSlack_s);
  const MotionResult stopped = robot.WaitUntilIdle(kStepTimeout_s);
  EXPECT_EQ(stopped.outcome, MotionOutcome::kFault) << "the motion did not finish as commanded";
  EXPECT_EQ(stopped.status.error, HalError::kDevice);
  EXPECT_NE(stopped.status.message.find("WDT"), std::string::npos) << stopped.status.message;
  EXPECT_EQ(robot.WaitUntilIdle(kStepTimeout_s).outcome, MotionOutcome::kDone);
  EXPECT_LT(TruthOf(*emulator).x_m, scene.robot.start.x_m + 1.0);
  EXPECT_EQ(robot.watchdog_messages(), 1) << "%WDT motors stopped reaches the driver";
}

// A host that waits in gaps (a server between its client's requests) keeps the motion alive by
// Service() alone: WD is re-armed, the base never halts on its own, and the motion ends as
// commanded. The same silence without Service() is the test above.
TEST(B12, ServiceBetweenWaitsKeepsTheWatchdogFedMidMotion) {
  constexpr double kService_s = 0.02;  // the robot server's poll period, with margin
  constexpr double kSilence_s = 1.0;   // over six watchdog periods, all mid-motion
  constexpr double kStep_m = 1.0;      // 2.5 s at 0.4 m/s: still moving when the silence ends
  sim::Scene scene = OpenFloor();
  scene.robot.start = {-3.0, 0.0, 0.0};
  const B12Config config;
  const std::unique_ptr<B12Emulator> emulator = StartedEmulator(scene, config);
  B12Robot robot(emulator->slave_path(), {config, scene.robot.start});
  ASSERT_TRUE(robot.health().connected) << robot.health().detail;
  ASSERT_TRUE(robot.TranslateRelative(kStep_m).ok());
  const auto until = Clock::now() + std::chrono::duration<double>(kSilence_s);
  while (Clock::now() < until) {
    ASSERT_TRUE(robot.Service().ok());
    std::this_thread::sleep_for(std::chrono::duration<double>(kService_s));
  }
  EXPECT_TRUE(emulator->watchdog_firings_s().empty()) << "the base halted on its own watchdog";
  bool moving = false;
  emulator->WithWorld([&](sim::World& w) { moving = !w.idle(); });
  EXPECT_TRUE(moving) << "the base is still driving the commanded step";
  const MotionResult done = robot.WaitUntilIdle(kStepTimeout_s);
  ASSERT_EQ(done.outcome, MotionOutcome::kDone)
      << ToString(done.outcome) << ": " << done.status.message;
  EXPECT_NEAR(TruthOf(*emulator).x_m, scene.robot.start.x_m + kStep_m, kSamePose_m);
  EXPECT_EQ(robot.watchdog_messages(), 0);
}

// The navigation loop thinks between moves (perception, planning) for longer than the watchdog
// period: the base, at rest, lets its watchdog fire, which stops nothing. The next motion re-arms
// it, runs to the end and is no fault; the idle firing is counted as such.
TEST(B12, WatchdogFiringWhileTheBaseRestsIsNoFault) {
  constexpr double kThinking_s = 0.5;  // over three watchdog periods
  constexpr double kStep_m = 0.2;
  sim::Scene scene = OpenFloor();
  scene.robot.start = {-3.0, 0.0, 0.0};
  const B12Config config;
  ASSERT_LT(config.watchdog_period_s, kThinking_s);
  const std::unique_ptr<B12Emulator> emulator = StartedEmulator(scene, config);
  B12Robot robot(emulator->slave_path(), {config, scene.robot.start});
  ASSERT_TRUE(robot.health().connected) << robot.health().detail;
  for (int step = 1; step <= 2; ++step) {
    std::this_thread::sleep_for(std::chrono::duration<double>(kThinking_s));
    EXPECT_EQ(emulator->watchdog_firings_s().size(), static_cast<std::size_t>(step))
        << "the base's watchdog fires once a silence (it re-arms only on WD)";
    ASSERT_TRUE(robot.TranslateRelative(kStep_m).ok());
    const MotionResult done = robot.WaitUntilIdle(kStepTimeout_s);
    ASSERT_EQ(done.outcome, MotionOutcome::kDone)
        << ToString(done.outcome) << ": " << done.status.message;
  }
  EXPECT_EQ(robot.watchdog_messages(), 2);
  EXPECT_EQ(robot.idle_watchdog_messages(), 2);
  EXPECT_TRUE(robot.fault_events().empty());
  const sim::Pose2 truth = TruthOf(*emulator);
  EXPECT_NEAR(truth.x_m, scene.robot.start.x_m + 2.0 * kStep_m, kSamePose_m)
      << "both moves ran to the end";
  EXPECT_NEAR(robot.odometry_pose().x_m, truth.x_m, kSamePose_m);
}

TEST(B12, BumpInTheSimulatorReachesTheDriverThroughTheStatusReport) {
  sim::Scene scene = OpenFloor();
  scene.robot.start = {0.0, 0.0, 0.0};
  sim::ObstacleSpec box;
  box.id = 1;
  box.shape = sim::ShapeType::kBox;
  box.position_W = {1.0, 0.0};
  box.size_m = {0.3, 1.0, 0.4};
  scene.obstacles.push_back(box);
  B12Emulator emulator(scene, {});
  emulator.Start();
  B12Robot robot(emulator.slave_path(), {B12Config{}, scene.robot.start});
  ASSERT_TRUE(robot.health().connected) << robot.health().detail;
  const std::vector<DriveStepResult> results =
      DriveScript(robot, sim::ParseMotionScript("translate 2.0; rotate 90deg"), {kStepTimeout_s});
  ASSERT_EQ(results.size(), 1u) << "the script must stop at the bump";
  ASSERT_EQ(results[0].result.outcome, MotionOutcome::kBumped);
  ASSERT_TRUE(results[0].result.bump.has_value());
  EXPECT_EQ(results[0].result.bump->switch_name, "front");
  double bump_time_s = 0.0;
  emulator.WithWorld([&](sim::World& w) {
    ASSERT_FALSE(w.bump_events().empty());
    bump_time_s = w.bump_events().front().time_s;
  });
  // Propagation: from the bump in the world to the first report that carries it.
  ASSERT_EQ(emulator.counters().log_entries_discarded, 0);
  double reported_s = -1.0;
  for (const B12LogEntry& e : emulator.log()) {
    if (!e.from_host && e.bytes.find("BBS ") != std::string::npos &&
        e.bytes.find("BBS FFFF") == std::string::npos) {
      reported_s = e.time_s;
      break;
    }
  }
  std::printf("bump at %.3f s, in the status report at %.3f s (+%.3f s)\n", bump_time_s, reported_s,
              reported_s - bump_time_s);
  EXPECT_GE(reported_s, bump_time_s);
  EXPECT_LE(reported_s - bump_time_s, B12Config{}.report_period_s + kWatchdogSlack_s);
  EXPECT_NEAR(TruthOf(emulator).x_m, 0.85 - scene.robot.radius_m, kBumpTolerance_m);
}

TEST(B12, GarbageAndDroppedReportItemsCostReportsNotTheMotion) {
  const sim::Scene scene = OpenFloor();
  B12EmulatorOptions options;
  options.faults.corrupt_every_nth_report = 2;
  options.faults.truncate_every_nth_report = 3;
  B12Emulator emulator(scene, options);
  emulator.Start();
  B12Robot robot(emulator.slave_path(), {B12Config{}, scene.robot.start});
  ASSERT_TRUE(robot.health().connected) << robot.health().detail;
  const std::vector<DriveStepResult> results =
      DriveScript(robot, sim::ParseMotionScript("translate 0.5; rotate 90deg; translate 0.3"),
                  {kStepTimeout_s});
  ASSERT_EQ(results.size(), 3u);
  for (const DriveStepResult& r : results) EXPECT_EQ(r.result.outcome, MotionOutcome::kDone);
  const nav::Pose2 truth = TruthOf(emulator);
  const nav::Pose2 odo = robot.odometry_pose();
  EXPECT_LE(std::hypot(odo.x_m - truth.x_m, odo.y_m - truth.y_m), kSamePose_m);
  EXPECT_LE(std::abs(AngleDiff(odo.yaw_rad, truth.yaw_rad)), kSameYaw_rad);
  EXPECT_GT(robot.reports_rejected(), 0) << "the damaged reports must be refused";
  EXPECT_GT(robot.reports_received(), robot.reports_rejected());
}

TEST(B12, RepliesDelayedTwoSecondsAreATimeout) {
  const sim::Scene scene = OpenFloor();
  B12EmulatorOptions options;
  options.faults.reply_delay_s = kSlowReply_s;
  B12Emulator emulator(scene, options);
  emulator.Start();
  B12Config config;
  config.reply_timeout_s = kSlowReply_s / 2.0;
  const auto begin = Clock::now();
  B12Robot robot(emulator.slave_path(), {config, scene.robot.start});
  const double waited_s = std::chrono::duration<double>(Clock::now() - begin).count();
  EXPECT_FALSE(robot.health().connected);
  ASSERT_EQ(robot.connect_attempts().size(), 1u);
  EXPECT_EQ(robot.connect_attempts()[0].status.error, HalError::kTimeout);
  EXPECT_NE(robot.health().detail.find("UM 1 not echoed"), std::string::npos)
      << robot.health().detail;
  EXPECT_GE(waited_s, config.reply_timeout_s);
  EXPECT_LT(waited_s, kSlowReply_s);
  EXPECT_EQ(robot.WaitUntilIdle(1.0).outcome, MotionOutcome::kFault);
}

/// The host end of an emulator's line, raw and non-blocking; -1 if it cannot be opened.
int OpenHostEnd(const std::string& tty) {
  const int fd = ::open(tty.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return fd;
  termios tio{};
  ::tcgetattr(fd, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(fd, TCSANOW, &tio);
  return fd;
}

/// Writes `commands` over and over to `fd` for `duration_s`, as fast as the line takes them,
/// reading and discarding what comes back if `read_replies`.
void FloodLine(int fd, const std::string& commands, double duration_s, bool read_replies) {
  std::array<char, 65536> buffer{};
  std::size_t at = 0;
  const auto end = Clock::now() + std::chrono::duration<double>(duration_s);
  while (Clock::now() < end) {
    pollfd p{fd, static_cast<short>(POLLOUT | (read_replies ? POLLIN : 0)), 0};
    if (::poll(&p, 1, 10) <= 0) continue;
    if ((p.revents & POLLIN) != 0) (void)!::read(fd, buffer.data(), buffer.size());
    if ((p.revents & POLLOUT) != 0) {
      const ssize_t n = ::write(fd, commands.data() + at, commands.size() - at);
      if (n > 0) at = (at + static_cast<std::size_t>(n)) % commands.size();
    }
  }
}

constexpr double kFlood_s = 2.0;
/// Stop() under a flood: the loop checks its flag every turn, and a turn is short.
constexpr double kStopUnderFlood_s = 0.25;

// A flood of halts, queries and bad commands: the log, the halt history and the queues keep
// to their capacities while the counters count everything; Stop() is prompt.
TEST(B12Emulator, LogAndHistoriesKeepToTheirCapacitiesUnderAFlood) {
  B12Emulator emulator(OpenFloor(), {});
  emulator.Start();
  const int fd = OpenHostEnd(emulator.slave_path());
  ASSERT_GE(fd, 0) << emulator.slave_path() << ": " << std::strerror(errno);
  FloodLine(fd, "FD\rTH\rRH\rTW\rXX 1\rUM 1FF\r" + std::string(100, 'Q') + "\r", kFlood_s,
            /*read_replies=*/true);
  const auto stopping = Clock::now();
  emulator.Stop();
  const double stop_s = std::chrono::duration<double>(Clock::now() - stopping).count();
  ::close(fd);

  const B12LineCounters c = emulator.counters();
  std::printf(
      "flood %.0f s: %lld commands, %lld halts, %lld bytes in, %lld out, %lld dropped, %lld "
      "log entries discarded; Stop() %.4f s\n",
      kFlood_s, static_cast<long long>(c.commands), static_cast<long long>(c.halts),
      static_cast<long long>(c.bytes_from_host), static_cast<long long>(c.bytes_to_host),
      static_cast<long long>(c.bytes_to_host_dropped),
      static_cast<long long>(c.log_entries_discarded), stop_s);
  EXPECT_LT(stop_s, kStopUnderFlood_s);
  ASSERT_GT(c.log_entries_discarded, 0) << "the flood must have passed the log's capacity";
  std::size_t log_charge = 0;
  std::int64_t logged_from_host = 0;
  for (const B12LogEntry& e : emulator.log()) {
    log_charge += sizeof(B12LogEntry) + e.bytes.size();
    if (e.from_host) logged_from_host += static_cast<std::int64_t>(e.bytes.size());
  }
  EXPECT_LE(log_charge, kB12LogCapacityBytes);
  EXPECT_LT(logged_from_host, c.bytes_from_host);
  EXPECT_EQ(static_cast<std::int64_t>(emulator.host_bytes().size()), logged_from_host);
  ASSERT_GT(c.halts, static_cast<std::int64_t>(kB12EventHistory));
  EXPECT_EQ(emulator.halts().size(), kB12EventHistory) << "the latest halts are kept";
  EXPECT_EQ(c.rejected_commands, emulator.rejected_commands());
  EXPECT_GT(c.rejected_commands, 0);
}

// A host that never reads, and replies held back 100 s: what the line cannot carry is dropped
// and counted, never queued without bound.
TEST(B12Emulator, BytesForTheHostBeyondTheCapacitiesAreDroppedAndCounted) {
  constexpr double kLongDelay_s = 100.0;
  B12Emulator emulator(OpenFloor(), {});
  emulator.Start();
  const int fd = OpenHostEnd(emulator.slave_path());
  ASSERT_GE(fd, 0) << emulator.slave_path() << ": " << std::strerror(errno);
  const std::string commands = "FD\rTW\rRW\rCL\rBV\r";
  FloodLine(fd, commands, kFlood_s / 2.0, /*read_replies=*/false);
  const B12LineCounters unread = emulator.counters();
  EXPECT_GT(unread.bytes_to_host_dropped, 0) << "the pty's buffer is full: bytes are lost";

  B12FaultOptions delayed;
  delayed.reply_delay_s = kLongDelay_s;
  emulator.SetFaults(delayed);
  const B12LineCounters before = emulator.counters();
  FloodLine(fd, commands, kFlood_s / 2.0, /*read_replies=*/true);
  const B12LineCounters after = emulator.counters();
  emulator.Stop();
  ::close(fd);
  std::printf("unread: %lld bytes out, %lld dropped; held back: %lld dropped\n",
              static_cast<long long>(unread.bytes_to_host),
              static_cast<long long>(unread.bytes_to_host_dropped),
              static_cast<long long>(after.bytes_to_host_dropped - before.bytes_to_host_dropped));
  EXPECT_EQ(after.bytes_to_host, before.bytes_to_host) << "nothing is due before 100 s";
  EXPECT_GT(after.bytes_to_host_dropped - before.bytes_to_host_dropped,
            static_cast<std::int64_t>(kB12HeldBackCapacityBytes))
      << "past the held-back capacity, the base's bytes are dropped";
}

TEST(B12, MissingLineIsATypedFaultNotAnException) {
  B12Robot robot("/nonexistent/b12-tty", {});
  EXPECT_FALSE(robot.health().connected);
  const HalStatus status = robot.TranslateRelative(0.1);
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(robot.WaitUntilIdle(1.0).outcome, MotionOutcome::kFault);
}

TEST(B12Config, LoadsTheShippedFileAndNamesFileLineAndKeyOnError) {
  const B12Config shipped = LoadB12Config(std::string(FBN_SOURCE_DIR) + "/robot/b12/b12.yaml");
  EXPECT_EQ(shipped.baud, 19200);
  EXPECT_EQ(shipped.translate_counts_per_m, 12800.0);
  EXPECT_EQ(shipped.rotate_counts_per_rev, 1024.0);

  const std::filesystem::path bad =
      std::filesystem::temp_directory_path() / ("b12_bad_" + std::to_string(::getpid()) + ".yaml");
  {
    std::ofstream out(bad);
    out << "baud: 19200\nwatchdog_period_s: -1\n";
  }
  try {
    LoadB12Config(bad.string());
    ADD_FAILURE() << "a negative watchdog period must be refused";
  } catch (const B12ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(bad.string() + ":2"), std::string::npos) << what;
    EXPECT_NE(what.find("watchdog_period_s"), std::string::npos) << what;
  }
  {
    std::ofstream out(bad);
    out << "baud: 19200\nbaud_rate: 9600\n";
  }
  try {
    LoadB12Config(bad.string());
    ADD_FAILURE() << "an unknown key must be refused";
  } catch (const B12ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(":2: baud_rate: unknown key"), std::string::npos) << what;
  }
  {
    std::ofstream out(bad);
    out << "baud: 19200\n[a]: 1\n";
  }
  try {
    LoadB12Config(bad.string());
    ADD_FAILURE() << "a key that is not a name must be refused";
  } catch (const B12ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(":2: expected a key name"), std::string::npos) << what;
  }
  std::filesystem::remove(bad);
}

}  // namespace
}  // namespace fbn::robot
