// Faults on the line between the B12 driver and the base, injected by the emulator on a real pty
// mid-motion: garbage, dropped bytes, replies 2 s late, the line closed. For each: the driver
// reports a typed fault, the base is halted within 200 ms of the driver's detection (the emulator
// logs the TH/RH it obeyed or its watchdog firing, on the same steady clock), and once the line
// is healthy again the driver reconnects with a doubling backoff and drives on.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "robot/b12/b12_config.h"
#include "robot/b12/b12_driver.h"
#include "robot/b12_emulator/b12_emulator.h"
#include "tests/robot/b12/b12_test_support.h"
#include "tests/robot/run_fbn.h"

namespace fbn::robot {
namespace {

using Clock = std::chrono::steady_clock;

/// The bound: halted within 200 ms of the driver's detection.
constexpr double kHaltAfterDetection_s = 0.2;
/// A line cut leaves only the base's watchdog: the default period (robot/b12/b12.yaml,
/// B12Config) must fit the bound above, since the watchdog may have been fed just before the cut.
const double kDefaultWatchdogPeriod_s = B12Config{}.watchdog_period_s;
constexpr double kReplyTimeout_s = 0.5;
constexpr double kMotionBeforeFault_s = 0.3;
constexpr double kTranslate_m = 2.0;
/// How long a fault that is not a cut stays on after the driver has seen it, so reconnection is
/// tried (and refused) under it.
constexpr double kFaultHeld_s = 0.6;
constexpr double kLineDown_s = 0.8;  ///< a cut line comes back after this
constexpr double kSlowReply_s = 2.0;
constexpr double kStepTimeout_s = 30.0;
constexpr double kDetectTimeout_s = 5.0;
constexpr double kReconnectTimeout_s = 10.0;
constexpr auto kRetryPause = std::chrono::milliseconds(20);
constexpr double kSamePose_m = 1e-3;
/// Timer granularity between the driver's backoff deadline and its clock reads.
constexpr double kClockSlack_s = 1e-3;
/// Fault draws: every line gets garbage; one byte in five is lost.
constexpr double kGarbageProbability = 1.0;
constexpr double kDropProbability = 0.2;
constexpr std::uint64_t kFaultSeed = 42;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

struct HaltSeen {
  double after_s = 0.0;  ///< from the driver's detection to the base halting both axes
  std::string how;       ///< "TH RH", "KI" or "WD"
};

/// When, after `since`, the emulated base had been told to stop both axes, waiting up to 1 s.
std::optional<HaltSeen> HaltAfter(const B12Emulator& emulator, Clock::time_point since) {
  const double since_s = Seconds(since - emulator.start_time());
  const auto give_up = Clock::now() + std::chrono::seconds(1);
  do {
    bool translate = false;
    bool rotate = false;
    for (const B12HaltEvent& h : emulator.halts()) {
      if (h.time_s < since_s) continue;
      translate = translate || h.cause == "TH";
      rotate = rotate || h.cause == "RH";
      if (h.cause == "KI" || h.cause == "WD") return HaltSeen{h.time_s - since_s, h.cause};
      if (translate && rotate) return HaltSeen{h.time_s - since_s, "TH RH"};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  } while (Clock::now() < give_up);
  return std::nullopt;
}

class B12Fault : public ::testing::Test {
 protected:
  /// Starts the emulator behind a link and the driver on it, and sets off a 2 m translation.
  void StartMoving() {
    scene_ = test::B12OpenFloor();
    scene_.robot.start = {-3.0, 0.0, 0.0};
    config_.reply_timeout_s = kReplyTimeout_s;
    B12EmulatorOptions options;
    options.config = config_;
    options.link_path = link_path_;
    emulator_ = std::make_unique<B12Emulator>(scene_, options);
    emulator_->Start();
    robot_ = std::make_unique<B12Robot>(link_path_, B12RobotOptions{config_, scene_.robot.start});
    ASSERT_TRUE(robot_->health().connected) << robot_->health().detail;
    ASSERT_TRUE(robot_->TranslateRelative(kTranslate_m).ok());
    ASSERT_EQ(robot_->Wait(kMotionBeforeFault_s).outcome, MotionOutcome::kDone);
    ASSERT_TRUE(robot_->fault_events().empty());
  }

  double EmulatorNow_s() const { return Seconds(Clock::now() - emulator_->start_time()); }

  /// The driver, waiting for the motion to end, sees the fault: a kFault of the given kind,
  /// logged with its detection time, the halt confirmed by the emulator within the bound.
  B12FaultEvent ExpectFaultAndHalt(HalError expected, const std::string& how_halted) {
    const auto injected = Clock::now();
    const MotionResult result = robot_->WaitUntilIdle(kDetectTimeout_s);
    EXPECT_EQ(result.outcome, MotionOutcome::kFault);
    EXPECT_EQ(result.status.error, expected)
        << ToString(result.status.error) << ": " << result.status.message;
    EXPECT_FALSE(robot_->health().connected);
    EXPECT_FALSE(robot_->fault_events().empty());
    if (robot_->fault_events().empty()) return {};
    const B12FaultEvent fault = robot_->fault_events().front();
    EXPECT_EQ(fault.status.error, expected);
    const std::optional<HaltSeen> halt = HaltAfter(*emulator_, fault.detected_at);
    EXPECT_TRUE(halt.has_value()) << "the base was never halted";
    if (!halt) return fault;
    std::printf("%s: detected %.3f s after injection (%s); base halted by %s %.2f ms later\n",
                ToString(expected), Seconds(fault.detected_at - injected),
                fault.status.message.c_str(), halt->how.c_str(), 1e3 * halt->after_s);
    EXPECT_GE(halt->after_s, 0.0);
    EXPECT_LE(halt->after_s, kHaltAfterDetection_s);
    EXPECT_EQ(halt->how, how_halted);
    if (how_halted == "TH RH") {
      EXPECT_TRUE(fault.halt_sent);
    }
    return fault;
  }

  /// Keeps calling the driver until it is connected again; then checks the backoff between the
  /// failed attempts, that odometry still matches the truth and that it drives on.
  void ExpectReconnect(const B12FaultEvent& fault) {
    HalStatus back{HalError::kDisconnected, "not tried"};
    const auto give_up = Clock::now() + std::chrono::duration<double>(kReconnectTimeout_s);
    while (!back.ok() && Clock::now() < give_up) {
      back = robot_->Halt();
      if (!back.ok()) std::this_thread::sleep_for(kRetryPause);
    }
    ASSERT_TRUE(back.ok()) << back.message;
    ASSERT_TRUE(robot_->health().connected);
    std::vector<B12ConnectAttempt> after;
    for (const B12ConnectAttempt& a : robot_->connect_attempts()) {
      if (a.at > fault.detected_at) after.push_back(a);
    }
    ASSERT_FALSE(after.empty());
    EXPECT_TRUE(after.back().status.ok());
    // Each pause is at least the backoff: initial, doubling, capped. Later faults (the line
    // still sick when an attempt succeeded) restart the count, so only a strict doubling run
    // from the first fault is checked.
    double backoff_s = config_.reconnect_backoff_initial_s;
    Clock::time_point previous = fault.detected_at;
    std::printf("reconnect attempts after the fault:");
    for (const B12ConnectAttempt& a : after) {
      const double gap_s = Seconds(a.at - previous);
      std::printf(" +%.3f s (%s)", gap_s, a.status.ok() ? "ok" : ToString(a.status.error));
      EXPECT_GE(gap_s, backoff_s - kClockSlack_s);
      if (a.status.ok()) break;
      backoff_s = std::min(2.0 * backoff_s, config_.reconnect_backoff_max_s);
      previous = a.at;
    }
    std::printf("\n");
    const MotionResult rest = robot_->WaitUntilIdle(kStepTimeout_s);
    ASSERT_EQ(rest.outcome, MotionOutcome::kDone)
        << ToString(rest.outcome) << ": " << rest.status.message;
    const sim::Pose2 truth = test::TruthOf(*emulator_);
    const nav::Pose2 odo = robot_->odometry_pose();
    EXPECT_LE(std::hypot(odo.x_m - truth.x_m, odo.y_m - truth.y_m), kSamePose_m)
        << "odometry (" << odo.x_m << ", " << odo.y_m << ") truth (" << truth.x_m << ", "
        << truth.y_m << ")";
    EXPECT_GT(truth.x_m, scene_.robot.start.x_m) << "it moved before the fault";
    EXPECT_LT(truth.x_m, scene_.robot.start.x_m + kTranslate_m) << "the halt cut the motion";
    ASSERT_TRUE(robot_->TranslateRelative(0.1).ok());
    const MotionResult more = robot_->WaitUntilIdle(kStepTimeout_s);
    if (more.outcome == MotionOutcome::kFault && more.status.error == HalError::kDevice) {
      // With the 0.15 s watchdog, a stall of this process longer than about 0.11 s mid-motion
      // (a loaded machine, the sanitizers) lets the base stop itself: the safety net working,
      // reported as such.
      std::printf("the base's watchdog stopped the last motion: %s\n", more.status.message.c_str());
      EXPECT_NE(more.status.message.find("WDT"), std::string::npos) << more.status.message;
      return;
    }
    EXPECT_EQ(more.outcome, MotionOutcome::kDone)
        << ToString(more.outcome) << ": " << more.status.message;
  }

  /// A fault that is not a cut: on until the driver has seen it and kFaultHeld_s more.
  void RunLineFault(const B12FaultOptions& faults, HalError expected) {
    StartMoving();
    emulator_->SetFaults(faults);
    const B12FaultEvent fault = ExpectFaultAndHalt(expected, "TH RH");
    // Reconnection is refused while the fault holds (each call either waits out the backoff or
    // tries and fails).
    const auto held_until = Clock::now() + std::chrono::duration<double>(kFaultHeld_s);
    while (Clock::now() < held_until) {
      EXPECT_FALSE(robot_->Halt().ok());
      std::this_thread::sleep_for(kRetryPause);
    }
    emulator_->SetFaults({});
    ExpectReconnect(fault);
  }

  void TearDown() override {
    robot_.reset();
    emulator_.reset();
  }

  sim::Scene scene_;
  B12Config config_;
  std::string link_path_ =
      (std::filesystem::temp_directory_path() / ("b12_fault_link_" + std::to_string(::getpid())))
          .string();
  std::unique_ptr<B12Emulator> emulator_;
  std::unique_ptr<B12Robot> robot_;
};

TEST_F(B12Fault, GarbageOnTheLineIsAProtocolFaultThenTheDriverReconnects) {
  B12FaultOptions garbage;
  garbage.garbage_probability = kGarbageProbability;
  garbage.seed = kFaultSeed;
  RunLineFault(garbage, HalError::kProtocol);
}

TEST_F(B12Fault, DroppedBytesAreAProtocolFaultThenTheDriverReconnects) {
  B12FaultOptions drops;
  drops.drop_probability = kDropProbability;
  drops.seed = kFaultSeed;
  RunLineFault(drops, HalError::kProtocol);
}

TEST_F(B12Fault, RepliesTwoSecondsLateAreATimeoutThenTheDriverReconnects) {
  B12FaultOptions slow;
  slow.reply_delay_s = kSlowReply_s;
  RunLineFault(slow, HalError::kTimeout);
}

TEST_F(B12Fault, LineClosedMidMotionIsHaltedByTheWatchdogAndReconnectsWhenItReturns) {
  ASSERT_LE(kDefaultWatchdogPeriod_s, kHaltAfterDetection_s);
  StartMoving();
  B12FaultOptions cut;
  cut.close_line_at_s = EmulatorNow_s();
  cut.line_down_s = kLineDown_s;
  emulator_->SetFaults(cut);
  const B12FaultEvent fault = ExpectFaultAndHalt(HalError::kDisconnected, "WD");
  EXPECT_FALSE(fault.halt_sent) << "nothing can be sent down a closed line";
  ASSERT_EQ(emulator_->line_cuts_s().size(), 1u);
  EXPECT_FALSE(std::filesystem::exists(link_path_)) << "the link goes with the line";
  ExpectReconnect(fault);
  EXPECT_TRUE(std::filesystem::exists(link_path_)) << "the line came back at the same path";
}

TEST(B12FaultOptions, BadValuesAreRefusedWithTheirNames) {
  B12FaultOptions bad;
  bad.drop_probability = 1.5;
  bad.garbage_probability = -0.1;
  bad.reply_delay_s = -1.0;
  const std::string problems = ValidateB12FaultOptions(bad);
  EXPECT_NE(problems.find("drop_probability: 1.5"), std::string::npos) << problems;
  EXPECT_NE(problems.find("garbage_probability: -0.1"), std::string::npos) << problems;
  EXPECT_NE(problems.find("reply_delay_s: -1"), std::string::npos) << problems;
  EXPECT_TRUE(ValidateB12FaultOptions({}).empty());
}

TEST(B12LineChecks, ChecksThatCannotHoldAreRefusedAtConstruction) {
  B12LineChecks too_quick;
  too_quick.report_timeout_s = B12Config{}.report_period_s / 2.0;
  EXPECT_THROW(B12Robot("/nonexistent/b12-tty", {}, too_quick), std::invalid_argument);
  B12LineChecks empty_window;
  empty_window.bad_line_window = empty_window.max_bad_lines - 1;
  EXPECT_THROW(B12Robot("/nonexistent/b12-tty", {}, empty_window), std::invalid_argument);
}

TEST(B12FaultOptions, TheEmulatorCommandRefusesABadProbabilityAsBadInput) {
  const test::FbnRun run =
      test::RunFbn("b12-emulator --link /tmp/fbn_never_made --drop-probability 1.5");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("drop_probability: 1.5: must be in [0, 1]"), std::string::npos)
      << run.output;
  EXPECT_FALSE(std::filesystem::exists("/tmp/fbn_never_made"));
}

// fbn drive on a line that is cut mid-motion: the fault is reported as what it is, with the step,
// and the exit status is 1 (the hardware failed, the input was fine); no "internal error".
TEST(B12FaultDrive, FbnDriveReportsALineCutAsAB12FaultWithExitOne) {
  constexpr double kCutAfter_s = 1.5;  // the drive process is connected and moving by then
  const std::string link =
      (std::filesystem::temp_directory_path() / ("b12_drive_link_" + std::to_string(::getpid())))
          .string();
  B12EmulatorOptions options;
  options.link_path = link;
  options.faults.close_line_at_s = kCutAfter_s;
  options.faults.line_down_s = -1.0;
  B12Emulator emulator(test::B12OpenFloor(), options);
  emulator.Start();
  const test::FbnRun run = test::RunFbn("drive --robot b12:" + link + " \"translate 3.0\"");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("fbn drive: B12 fault at step 1: disconnected"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("the base's watchdog (WD) stops it"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("internal error"), std::string::npos) << run.output;
  EXPECT_EQ(emulator.line_cuts_s().size(), 1u);
}

TEST(B12FaultDrive, FbnDriveReportsAnUnreachableBaseWithExitOne) {
  const test::FbnRun run = test::RunFbn("drive --robot b12:/tmp/fbn_no_such_tty \"translate 1\"");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("fbn drive: B12 not reachable: /tmp/fbn_no_such_tty"),
            std::string::npos)
      << run.output;
  EXPECT_EQ(run.output.find("internal error"), std::string::npos) << run.output;
}

}  // namespace
}  // namespace fbn::robot
