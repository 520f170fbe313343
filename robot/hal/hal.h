#pragma once
/// @file
/// The hardware-abstraction layer: all the navigation loop sees of a camera and a robot.
///
/// Backends implement Camera and Robot: the simulator (robot/sim_backend/sim_backend.h) today; the
/// RWI B12 over serial and a V4L2 camera plug in behind the same interfaces (docs/hal.md).
///
/// Failure is typed. Expected outcomes — a bump, a timeout, a lost link — come back as values
/// (HalStatus, MotionResult); exceptions are for bad configuration at construction.
///
/// Conventions: SI units; rotation counter-clockwise positive seen from above (REP-103) — a
/// backend whose hardware counts the other way converts; odometry in the world frame W of the
/// run, starting at the pose the backend was started with. Every timestamp of a backend is on
/// its clock (HalClock): simulated time in the simulator, the system clock on hardware.

#include <cstdint>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "nav/bump_switches.h"
#include "nav/calibration.h"
#include "nav/pose2.h"

namespace fbn::robot {

/// What went wrong at the hardware seam.
enum class HalError {
  kNone,
  kTimeout,       ///< the device did not answer in time
  kDisconnected,  ///< the link is down (closed, unplugged)
  kProtocol,      ///< the device answered something that does not parse
  kDevice,        ///< the device reported a fault
  kInterrupted,   ///< Robot::Interrupt() cut a wait short; the axes were halted
};

const char* ToString(HalError error);

struct HalStatus {
  HalError error = HalError::kNone;
  std::string message;  ///< what happened, for people; empty when ok
  bool ok() const { return error == HalError::kNone; }
};

/// The clock a backend's timestamps are on. Timestamps of two backends compare only when their
/// clocks are the same kind (and, for kSystem across machines, synchronised: docs/real-robot.md).
enum class HalClock {
  kSimulated,  ///< simulated seconds since the world was built
  kSystem,     ///< the system clock (CLOCK_REALTIME), seconds since the Unix epoch
  kMedia,      ///< a recording's own time: seconds from its start (a video file)
};

const char* ToString(HalClock clock);

struct CameraFrame {
  cv::Mat image;             ///< CV_8UC1, the camera model's size
  double timestamp_s = 0.0;  ///< when it was captured, on the camera's clock()
};

struct GrabResult {
  HalStatus status;
  CameraFrame frame;  ///< empty image unless status.ok()
};

class Camera {
 public:
  virtual ~Camera() = default;
  /// The next frame. Never throws for device trouble: status says what went wrong.
  virtual GrabResult Grab() = 0;
  /// The pinhole model (eq. 2.1) the frames follow.
  virtual const nav::PinholeCamera& model() const = 0;
  /// The clock of the frames' timestamps.
  virtual HalClock clock() const = 0;
};

/// A bump switch closing.
struct BumpReport {
  /// 0 … nav::kBumpSwitchCount − 1: 0 front, then counter-clockwise every 60°
  /// (nav/bump_switches.h).
  int switch_index = 0;
  std::string switch_name;  ///< nav::kBumpSwitchNames[switch_index]
  double time_s = 0.0;
};

enum class MotionOutcome {
  kDone,     ///< both axes came to rest by themselves
  kBumped,   ///< a bump switch closed; the robot is halted
  kTimeout,  ///< not at rest in time; the robot was told to halt
  kFault,    ///< the link or the device failed; a halt was attempted (status says more)
};

const char* ToString(MotionOutcome outcome);

struct MotionResult {
  MotionOutcome outcome = MotionOutcome::kDone;
  std::optional<BumpReport> bump;  ///< set iff outcome == kBumped
  HalStatus status;                ///< set when outcome == kFault
  /// When the call returned (the axes at rest, halted or the wait over), on the robot's clock():
  /// a frame captured before it was taken during the motion.
  double end_time_s = 0.0;
};

struct RobotHealth {
  bool connected = true;
  std::string detail;  ///< backend-specific, for people
};

/// A synchronous-drive base with a translate axis and a rotate axis.
class Robot {
 public:
  virtual ~Robot() = default;
  /// Starts a translation of distance_m along the heading (negative: backwards); returns at once.
  virtual HalStatus TranslateRelative(double distance_m) = 0;
  /// Starts a rotation of angle_rad, counter-clockwise positive; returns at once.
  virtual HalStatus RotateRelative(double angle_rad) = 0;
  /// Velocity limits for the motions that follow, clamped by the backend to its maxima.
  virtual HalStatus SetTranslateVelocity(double velocity_mps) = 0;
  virtual HalStatus SetRotateVelocity(double velocity_radps) = 0;
  /// Stops both axes (decelerating at the acceleration limits).
  virtual HalStatus Halt() = 0;
  /// Blocks until both axes rest, a bump switch closes, the link fails or timeout_s passes (then
  /// the robot is halted). In the simulator this is where simulated time advances.
  virtual MotionResult WaitUntilIdle(double timeout_s) = 0;
  /// Lets duration_s pass with the axes doing whatever they were told (simulated time in the
  /// simulator); kBumped if a switch closes meanwhile (the robot is then halted).
  virtual MotionResult Wait(double duration_s) = 0;
  /// Keeps the device's link alive between calls, returning at once and letting no simulated
  /// time pass: a base with a host watchdog has it re-armed when due, and what the device sent
  /// meanwhile is read (a bump or a fault found so is what the next Wait or WaitUntilIdle
  /// returns). For a caller whose waits have gaps, e.g. a server between a client's requests.
  /// The default does nothing.
  virtual HalStatus Service() { return {}; }
  /// Dead-reckoned pose from the wheel encoders.
  virtual nav::Pose2 odometry_pose() const = 0;
  /// Closed bump switches, bit i for switch i.
  virtual std::uint8_t bump_mask() const = 0;
  virtual bool moving() const = 0;
  virtual RobotHealth health() const = 0;
  /// The clock of MotionResult::end_time_s and BumpReport::time_s.
  virtual HalClock clock() const = 0;
  /// Asks a blocking WaitUntilIdle or Wait, now or the next one, to halt the axes and return
  /// kFault with HalError::kInterrupted at its next chance (within a backend's polling slice). Safe
  /// to call from a signal handler or another thread: it only sets a flag.
  virtual void Interrupt() noexcept = 0;
};

/// The system clock (CLOCK_REALTIME) in seconds since the Unix epoch: HalClock::kSystem.
double SystemClockNow_s();

}  // namespace fbn::robot
