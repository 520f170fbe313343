#include "robot/hal/hal.h"

#include <chrono>

namespace fbn::robot {

const char* ToString(HalError error) {
  switch (error) {
    case HalError::kNone:
      return "ok";
    case HalError::kTimeout:
      return "timeout";
    case HalError::kDisconnected:
      return "disconnected";
    case HalError::kProtocol:
      return "protocol error";
    case HalError::kDevice:
      return "device fault";
    case HalError::kInterrupted:
      return "interrupted";
  }
  return "?";
}

const char* ToString(MotionOutcome outcome) {
  switch (outcome) {
    case MotionOutcome::kDone:
      return "done";
    case MotionOutcome::kBumped:
      return "bumped";
    case MotionOutcome::kTimeout:
      return "timeout";
    case MotionOutcome::kFault:
      return "fault";
  }
  return "?";
}

const char* ToString(HalClock clock) {
  switch (clock) {
    case HalClock::kSimulated:
      return "simulated";
    case HalClock::kSystem:
      return "system";
    case HalClock::kMedia:
      return "media";
  }
  return "?";
}

double SystemClockNow_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace fbn::robot
