#pragma once
/// @file
/// The RWI B12 base over a serial line, behind the HAL's Robot interface (docs/b12.md).
///
/// Connecting sends HD (half duplex), the velocity/acceleration limits (TV TA RV RA),
/// SD A0A7A and SP (the periodic status report), arms the base's watchdog WD, and reads the
/// encoders once (TW, RW) as the odometry origin. Motions are relative moves: metres → T>/T<
/// counts, radians (CCW positive, REP-103) → R</R> counts (the base turns clockwise for R>).
///
/// Odometry comes from TW/RW queries (32-bit encoder totals, one-count resolution), sent on every
/// status report while a motion runs and once more when the axes rest; the heading flips sign at
/// this edge. The report's BPX/BPY (256 counts a unit, 2 cm) are too coarse for odometry and are
/// not used; its TVE/TSF/RVE/RSF say whether the axes rest and BBS which bump switches closed.
///
/// Sequencing: after every motion command the driver sends "UM n" (echoed by the base even in
/// half duplex) and trusts only reports that arrive after the echo, so a report already on the
/// line when the command left can never end a wait early.
///
/// Watchdog: WD is re-armed only from inside the driver's calls (every quarter period while a
/// call waits on the line). When the navigation loop stops calling mid-motion (crashed, stuck),
/// the base halts both axes within the configured watchdog period; the next WaitUntilIdle or
/// Wait then returns kFault (kDevice, "%WDT") once. A loop that thinks between moves lets the
/// watchdog lapse while the base rests: the first call after a silence of three quarters of the
/// period re-arms WD behind a fence (one round trip), and a `%WDT` that came while the base was
/// at rest stopped nothing, so it is counted (idle_watchdog_messages) and is no fault.
/// BumpReport::time_s is seconds since the driver was built.
///
/// Failure: the line is checked inside every call (B12LineChecks). A read/write error
/// (kDisconnected), a reply, fence echo or status report overdue (kTimeout), or a line that is
/// mostly garbage (kProtocol) is a fault: the driver sends TH RH at once (if the line still takes
/// bytes), closes the line, logs a B12FaultEvent and returns the fault as HalStatus /
/// MotionOutcome::kFault. Each later call tries to reopen the line, with a doubling backoff
/// (config reconnect_backoff_*), and resumes when the base answers again. Where the line itself
/// is gone the base's watchdog (WD, watchdog_period_s) is what stops it.
///
/// Not thread-safe: one caller at a time.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "nav/pose2.h"
#include "robot/b12/b12_config.h"
#include "robot/hal/hal.h"

namespace fbn::robot {

/// How the driver tells a sick line from a healthy one (docs/b12.md, "Faults").
struct B12LineChecks {
  /// No complete status report for this long while connected: a kTimeout fault.
  double report_timeout_s = 0.5;
  /// Of the last bad_line_window lines from the base, max_bad_lines damaged ones (unparsed, cut
  /// at the length limit, an unknown tag, a value of the wrong width) are a kProtocol fault.
  int bad_line_window = 16;
  int max_bad_lines = 8;
};

struct B12RobotOptions {
  B12Config config;
  nav::Pose2 start_W;  ///< odometry starts here
};

/// A fault the driver detected on a connected line, and its halt attempt.
struct B12FaultEvent {
  std::chrono::steady_clock::time_point detected_at;
  HalStatus status;
  bool halt_sent = false;  ///< TH RH reached the line (false when the line was already gone)
  std::chrono::steady_clock::time_point halt_sent_at;  ///< valid iff halt_sent
};

/// One attempt to (re)open the line and run the start-up sequence.
struct B12ConnectAttempt {
  std::chrono::steady_clock::time_point at;
  HalStatus status;  ///< ok when the base answered
};

class B12Robot final : public Robot {
 public:
  /// Connects at once; a line that is not there is not an exception: health() says so and every
  /// call retries. Throws std::invalid_argument for a config ValidateB12Config rejects or bad
  /// line checks (report_timeout_s not above report_period_s; not 1 ≤ max_bad_lines ≤
  /// bad_line_window).
  B12Robot(std::string device_path, const B12RobotOptions& options,
           const B12LineChecks& checks = {});
  ~B12Robot() override;  ///< halts the base (best effort) and closes the line

  /// (Re)connects now: the start-up sequence above. kTimeout if the base does not answer.
  HalStatus Connect();

  HalStatus TranslateRelative(double distance_m) override;
  HalStatus RotateRelative(double angle_rad) override;
  HalStatus SetTranslateVelocity(double velocity_mps) override;
  HalStatus SetRotateVelocity(double velocity_radps) override;
  HalStatus Halt() override;
  MotionResult WaitUntilIdle(double timeout_s) override;
  MotionResult Wait(double duration_s) override;
  /// Re-arms WD when due and digests what the line holds, without waiting on it; nothing while
  /// the line is down (the next Wait reconnects).
  HalStatus Service() override;
  nav::Pose2 odometry_pose() const override;
  std::uint8_t bump_mask() const override;
  bool moving() const override;
  RobotHealth health() const override;
  HalClock clock() const override;  ///< kSystem: end and bump times on the system clock
  void Interrupt() noexcept override;

  /// Status reports received so far and reports ReportAssembler rejected (line noise).
  int reports_received() const;
  int reports_rejected() const;
  /// "%WDT motors stopped" messages seen, and those of them that came while the base was at rest
  /// (no fault).
  int watchdog_messages() const;
  int idle_watchdog_messages() const;
  /// Faults detected on a connected line, in order (failed reconnections are not faults).
  const std::vector<B12FaultEvent>& fault_events() const;
  /// Every attempt to open the line, the one in the constructor included.
  const std::vector<B12ConnectAttempt>& connect_attempts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot
