#pragma once
/// @file
/// Calibration and line settings of one RWI B12 base, loadable from a small YAML file
/// (robot/b12/b12.yaml, docs/b12.md).
///
/// Every field has a default (hardware notes §1): 19200 baud, about 128 translate counts per cm
/// (calibrate), 1024 rotate counts per turn, a 0.15 s host watchdog, a 0.1 s status report. The
/// limits are what the driver clamps velocities and accelerations to before it sends them.

#include <stdexcept>
#include <string>

namespace fbn::robot {

struct B12Config {
  int baud = 19200;                       ///< one of the termios rates 300 … 38400
  double translate_counts_per_m = 12800;  ///< 128 counts per cm [S1], calibrate per unit
  double rotate_counts_per_rev = 1024;    ///< 1024 counts per turn [S1, S2]
  double watchdog_period_s = 0.15;        ///< WD: the base halts if not re-armed within this
  double report_period_s = 0.1;           ///< SP: period of the status report
  double max_translate_velocity_mps = 0.40;
  double max_translate_acceleration_mps2 = 0.50;
  double max_rotate_velocity_radps = 1.50;
  double max_rotate_acceleration_radps2 = 3.00;
  /// Longest the driver waits for a query reply before it calls the line timed out.
  double reply_timeout_s = 2.0;
  /// Reconnection: first and longest pause between attempts to reopen a lost line.
  double reconnect_backoff_initial_s = 0.1;
  double reconnect_backoff_max_s = 2.0;
};

/// A bad configuration file. what() names the file, the line and the key.
class B12ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Checks every field; returns one message per bad field ("key: value: why"), empty when valid.
std::string ValidateB12Config(const B12Config& config);

/// Reads a YAML map of the B12Config keys (snake case, as the fields); missing keys keep their
/// defaults. Throws B12ConfigError naming file:line and the key for an unknown key, a value that
/// is not a number, or a field ValidateB12Config rejects, and for a file that does not parse or
/// is not a regular file of at most nav::kMaxTextFileBytes (nav/input_file.h).
B12Config LoadB12Config(const std::string& path);

}  // namespace fbn::robot
