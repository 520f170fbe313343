#pragma once
/// @file
/// Cooperative stopping on SIGINT, SIGTERM and SIGHUP for the long-running commands (fbn
/// b12-emulator, fbn navigate, the servers): while a StopSignals lives, those signals set a flag
/// instead of ending the process, and interrupt the robot given (Robot::Interrupt()), so a
/// blocking wait halts the axes at once. fbn's process-wide cleanup handlers
/// (robot/output/exit_cleanup.h) are put back when it ends.

#include <signal.h>

#include <array>
#include <atomic>

#include "robot/hal/hal.h"

namespace fbn::robot {

class StopSignals {
 public:
  /// `interrupt`, if set, is interrupted by the first signal (it must outlive this object).
  explicit StopSignals(Robot* interrupt = nullptr);
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  /// Set once a signal came.
  static const std::atomic<bool>& flag();
  /// The signal that came (0 before one did).
  static int signal_number();

 private:
  static constexpr std::array<int, 3> kSignals = {SIGINT, SIGTERM, SIGHUP};
  std::array<struct sigaction, kSignals.size()> previous_{};
};

}  // namespace fbn::robot
