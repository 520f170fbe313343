#include "robot/b12/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

namespace fbn::robot {
namespace {

constexpr std::size_t kReadChunk = 512;

bool BaudConstant(int baud, speed_t* speed) {
  switch (baud) {
    case 300:
      *speed = B300;
      return true;
    case 600:
      *speed = B600;
      return true;
    case 1200:
      *speed = B1200;
      return true;
    case 2400:
      *speed = B2400;
      return true;
    case 4800:
      *speed = B4800;
      return true;
    case 9600:
      *speed = B9600;
      return true;
    case 19200:
      *speed = B19200;
      return true;
    case 38400:
      *speed = B38400;
      return true;
    default:
      return false;
  }
}

HalStatus Errno(const std::string& what) {
  const int err = errno;
  const HalError kind =
      (err == EIO || err == ENXIO || err == ENODEV || err == EBADF || err == ENOENT || err == EPIPE)
          ? HalError::kDisconnected
          : HalError::kDevice;
  return {kind, what + ": " + std::strerror(err)};
}

int Millis(std::chrono::steady_clock::duration d) {
  const auto ms = std::chrono::ceil<std::chrono::milliseconds>(d).count();
  return ms < 0 ? 0 : static_cast<int>(ms);
}

}  // namespace

SerialPort::~SerialPort() { Close(); }

HalStatus SerialPort::Open(const std::string& path, int baud) {
  Close();
  speed_t speed = B0;
  if (!BaudConstant(baud, &speed)) {
    return {HalError::kDevice, "unsupported baud rate " + std::to_string(baud)};
  }
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return Errno("open " + path);
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    HalStatus status = Errno("tcgetattr " + path);
    ::close(fd);
    return status;
  }
  ::cfmakeraw(&tio);
  tio.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CSIZE | CRTSCTS);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    HalStatus status = Errno("tcsetattr " + path);
    ::close(fd);
    return status;
  }
  // Bytes left on the line from before (a previous session, a reply held back) would be taken
  // for answers to this one.
  ::tcflush(fd, TCIFLUSH);
  fd_ = fd;
  return {};
}

SerialRead SerialPort::Read(std::chrono::steady_clock::duration timeout) {
  SerialRead result;
  if (fd_ < 0) {
    result.status = {HalError::kDisconnected, "serial line not open"};
    return result;
  }
  pollfd p{fd_, POLLIN, 0};
  const int n = ::poll(&p, 1, Millis(timeout));
  if (n < 0) {
    if (errno == EINTR) {
      result.status = {HalError::kTimeout, "interrupted"};
      return result;
    }
    result.status = Errno("poll");
    return result;
  }
  if (n == 0) {
    result.status = {HalError::kTimeout, "no bytes within the timeout"};
    return result;
  }
  std::array<char, kReadChunk> buffer{};
  while (true) {
    const ssize_t got = ::read(fd_, buffer.data(), buffer.size());
    if (got > 0) {
      result.bytes.append(buffer.data(), static_cast<std::size_t>(got));
      continue;
    }
    if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    if (got < 0 && errno == EINTR) continue;
    if (!result.bytes.empty()) break;  // report the hang-up on the next read
    if (got == 0) {
      result.status = {HalError::kDisconnected, "serial line closed"};
    } else {
      result.status = Errno("read");
    }
    return result;
  }
  if (result.bytes.empty() && (p.revents & (POLLHUP | POLLERR)) != 0) {
    result.status = {HalError::kDisconnected, "serial line hung up"};
  }
  return result;
}

HalStatus SerialPort::WriteAll(const std::string& bytes,
                               std::chrono::steady_clock::duration timeout) {
  if (fd_ < 0) return {HalError::kDisconnected, "serial line not open"};
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return Errno("write");
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::steady_clock::duration::zero()) {
      return {HalError::kTimeout, "serial line did not drain"};
    }
    pollfd p{fd_, POLLOUT, 0};
    if (::poll(&p, 1, Millis(left)) < 0 && errno != EINTR) return Errno("poll");
    if ((p.revents & (POLLHUP | POLLERR)) != 0) {
      return {HalError::kDisconnected, "serial line hung up"};
    }
  }
  return {};
}

void SerialPort::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

}  // namespace fbn::robot
