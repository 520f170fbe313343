#pragma once
/// @file
/// Runs the fbn program under limits, for the tests of its promise (docs/cli.md, "Guarantees"):
/// its own process group, a wall-clock limit after which the group is killed, the peak resident
/// memory of the process, and its combined output. A process can also be started, signalled and
/// waited for, for the tests that interrupt a run.

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace fbn::test {

/// Bounds every reproducer of docs/cli.md's promise is held to: the time and memory of a
/// process that meets bad input or a fault. Sanitizer builds (FBN_TEST_SANITIZED) run slower
/// and keep shadow memory, so their bounds are scaled by kSanitizerSlack.
#ifdef FBN_TEST_SANITIZED
inline constexpr double kSanitizerSlack = 4.0;
#else
inline constexpr double kSanitizerSlack = 1.0;
#endif
inline constexpr double kPromiseTime_s = 5.0 * kSanitizerSlack;
inline constexpr double kPromiseMemory_MB = 500.0 * kSanitizerSlack;

/// How one fbn process ended.
struct ProcessEnd {
  int exit_code = -1;      ///< when it exited; -1 when a signal ended it
  int signal = 0;          ///< the signal that ended it (0: it exited)
  bool timed_out = false;  ///< killed (SIGKILL to its group) for passing its time limit
  double wall_time_s = 0.0;
  double peak_rss_MB = 0.0;  ///< of the process itself (ru_maxrss), not of its children
  std::string output;        ///< stdout and stderr together

  /// "exit 2 after 0.31 s, 41 MB" or "signal 6 after ..." or "killed at the time limit ...".
  std::string Describe() const {
    std::string how = timed_out     ? "killed at the time limit"
                      : signal != 0 ? "signal " + std::to_string(signal)
                                    : "exit " + std::to_string(exit_code);
    return how + " after " + std::to_string(wall_time_s) + " s, " +
           std::to_string(static_cast<int>(peak_rss_MB)) + " MB; output:\n" + output;
  }
};

/// One fbn process: `fbn ARGS...` (FBN_BINARY_PATH) in a process group of its own, stdin from
/// /dev/null, stdout and stderr into one pipe that Wait() drains. A non-zero
/// `address_space_limit_bytes` is set as the child's RLIMIT_AS (as `ulimit -v` would) before it
/// runs fbn; sanitizer builds reserve terabytes of shadow address space and cannot run under one.
class FbnProcess {
 public:
  explicit FbnProcess(const std::vector<std::string>& args,
                      const std::filesystem::path& working_dir = {},
                      std::uint64_t address_space_limit_bytes = 0) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    std::vector<std::string> argv_text = {FBN_BINARY_PATH};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    start_ = std::chrono::steady_clock::now();
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      setpgid(0, 0);
      const int null_fd = open("/dev/null", O_RDONLY);
      dup2(null_fd, STDIN_FILENO);
      dup2(fds[1], STDOUT_FILENO);
      dup2(fds[1], STDERR_FILENO);
      if (!working_dir.empty() && chdir(working_dir.c_str()) != 0) _exit(127);
      if (address_space_limit_bytes != 0) {
        const rlimit limit{address_space_limit_bytes, address_space_limit_bytes};
        if (setrlimit(RLIMIT_AS, &limit) != 0) _exit(127);
      }
      execv(argv[0], argv.data());
      _exit(127);
    }
    setpgid(pid_, pid_);  // also here, so the group exists before Signal() can be called
    close(fds[1]);
    out_fd_ = fds[0];
  }
  ~FbnProcess() {
    if (pid_ > 0 && !reaped_) {
      kill(-pid_, SIGKILL);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
    if (out_fd_ >= 0) close(out_fd_);
  }
  FbnProcess(const FbnProcess&) = delete;
  FbnProcess& operator=(const FbnProcess&) = delete;

  pid_t pid() const { return pid_; }

  /// Sends `sig` to the process alone (not its group: its own children must be handled by it).
  void Signal(int sig) const { kill(pid_, sig); }

  /// Output read so far (Drain() reads what is waiting without blocking).
  const std::string& output() {
    Drain(0);
    return output_;
  }

  /// Waits until the process ends or `time_limit_s` has passed since it started (then its group
  /// is killed and timed_out set).
  ProcessEnd Wait(double time_limit_s) {
    ProcessEnd end;
    int status = 0;
    rusage usage{};
    for (;;) {
      const pid_t r = wait4(pid_, &status, WNOHANG, &usage);
      if (r == pid_) break;
      if (Elapsed_s() > time_limit_s) {
        end.timed_out = true;
        kill(-pid_, SIGKILL);
        wait4(pid_, &status, 0, &usage);
        break;
      }
      Drain(10);
    }
    reaped_ = true;
    end.wall_time_s = Elapsed_s();
    // The pipe may stay open in a grandchild; read what is there, waiting at most a moment.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
    while (std::chrono::steady_clock::now() < deadline && Drain(20)) {
    }
    end.output = output_;
    end.peak_rss_MB = static_cast<double>(usage.ru_maxrss) / 1024.0;
    if (WIFEXITED(status)) end.exit_code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) end.signal = WTERMSIG(status);
    return end;
  }

 private:
  double Elapsed_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

  /// Reads what the pipe holds, waiting up to `timeout_ms` for the first byte; false at EOF or
  /// when nothing came.
  bool Drain(int timeout_ms) {
    if (out_fd_ < 0) return false;
    pollfd p{out_fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return false;
    std::array<char, 65536> buf{};
    const ssize_t n = read(out_fd_, buf.data(), buf.size());
    if (n <= 0) {
      close(out_fd_);
      out_fd_ = -1;
      return false;
    }
    output_.append(buf.data(), static_cast<std::size_t>(n));
    return true;
  }

  pid_t pid_ = -1;
  int out_fd_ = -1;
  bool reaped_ = false;
  std::string output_;
  std::chrono::steady_clock::time_point start_;
};

/// A loopback TCP port nobody listens on: bound by the kernel's choice, then closed.
inline int UnusedPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t size = sizeof address;
  if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&address), size) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size) != 0) {
    throw std::runtime_error("no free loopback port");
  }
  close(fd);
  return ntohs(address.sin_port);
}

/// Runs `fbn ARGS...` to its end or to `time_limit_s` (default: the promise's bound, with room
/// to tell "slow" from "hung": twice it).
inline ProcessEnd RunFbnLimited(const std::vector<std::string>& args,
                                double time_limit_s = 2.0 * kPromiseTime_s,
                                const std::filesystem::path& working_dir = {},
                                std::uint64_t address_space_limit_bytes = 0) {
  FbnProcess process(args, working_dir, address_space_limit_bytes);
  return process.Wait(time_limit_s);
}

/// Every path under `dir` (relative, hidden ones included), for "nothing left behind" checks.
inline std::set<std::string> TreeListing(const std::filesystem::path& dir) {
  std::set<std::string> paths;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    paths.insert(it->path().lexically_relative(dir).string());
  }
  return paths;
}

/// A fresh empty folder for one test: TMPDIR/fbn_promise_PID/NAME.
inline std::filesystem::path FreshTestDir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("fbn_promise_" + std::to_string(getpid())) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace fbn::test
