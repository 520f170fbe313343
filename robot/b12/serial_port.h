#pragma once
/// @file
/// A serial line (a tty or a pty slave) in raw 8N1 mode, no flow control: plain termios + poll.
///
/// Errors are typed (HalStatus): kDisconnected when the line is closed, hung up or gone,
/// kTimeout when a read sees nothing in time, kDevice for anything else the OS reports.

#include <chrono>
#include <string>

#include "robot/hal/hal.h"

namespace fbn::robot {

struct SerialRead {
  HalStatus status;
  std::string bytes;  ///< what arrived; empty on a timeout or an error
};

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// Opens path non-blocking, raw 8N1 at baud (a termios rate 300 … 38400), no modem control,
  /// and discards input already waiting on the line. Closes a line already open first.
  HalStatus Open(const std::string& path, int baud);
  /// Waits up to timeout (zero: only what is already there) for bytes and returns what is there.
  SerialRead Read(std::chrono::steady_clock::duration timeout);
  /// Writes every byte, waiting for the line to drain when it is full (up to timeout in all).
  HalStatus WriteAll(const std::string& bytes,
                     std::chrono::steady_clock::duration timeout = std::chrono::seconds(1));
  void Close();
  bool is_open() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

}  // namespace fbn::robot
