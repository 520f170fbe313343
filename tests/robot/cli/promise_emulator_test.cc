// The promise of fbn b12-emulator (issue 17, items 2, 11, 12): it makes its pty link only where
// nothing is or over a stale link of its own, refusing anything else as bad input and leaving it
// untouched; its memory stays bounded under a command flood, whether the host reads or not; and
// SIGTERM stops it at once, its link removed.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/robot/fbn_process.h"

namespace fbn::test {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// Must-show 5: the emulator's memory under a flood, and how soon SIGTERM stops it.
constexpr double kFloodMemory_MB = 200.0 * kSanitizerSlack;
constexpr double kStopWithin_s = 1.0 * kSanitizerSlack;
constexpr double kFloodReading_s = 60.0;    ///< the must-show's flood, the host reading
constexpr double kFloodNotReading_s = 8.0;  ///< the output side: the host never reads
constexpr double kRssSamplePeriod_s = 0.5;
constexpr double kHeldBack_s = 1000.0;  ///< a reply delay no byte outlives in the test
/// A flood that hardly reached the emulator would prove nothing: it must execute at least this
/// many commands a second (measured: about 1.8 million, the host reading or not).
constexpr double kMinCommandsPerSecond = 10000.0;
constexpr double kEmulatorStart_s = 10.0 * kSanitizerSlack;  ///< until the link appears
constexpr double kRoundTrip_s = 5.0;
constexpr int kFloodSeed = 17;
constexpr std::size_t kFloodChunkBytes = 64 * 1024;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

/// A field of /proc/PID/status in MB ("VmRSS", "VmHWM"); nullopt once the process is gone.
std::optional<double> ProcStatus_MB(pid_t pid, const std::string& field) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::stod(line.substr(field.size() + 1)) / 1024.0;
  }
  return std::nullopt;
}

/// FreshTestDir for one test, removed with what is in it when the test ends (also its
/// per-process parent, once empty).
struct TestDir {
  explicit TestDir(const std::string& name) : path(FreshTestDir(name)) {}
  ~TestDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
    fs::remove(path.parent_path(), ignored);  // only if empty
  }
  TestDir(const TestDir&) = delete;
  TestDir& operator=(const TestDir&) = delete;
  fs::path path;
};

/// The names in `dir` (TreeListing resolves symlinks, so it cannot show a link's own name).
std::set<std::string> Names(const fs::path& dir) {
  std::set<std::string> names;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    names.insert(e.path().filename().string());
  }
  return names;
}

/// fbn b12-emulator --link LINK, waited for until LINK is a symlink (at most kEmulatorStart_s).
struct Emulator {
  explicit Emulator(const fs::path& link_path, const std::vector<std::string>& more_args = {})
      : link(link_path), process(Args(link_path, more_args)) {
    const auto give_up = Clock::now() + std::chrono::duration<double>(kEmulatorStart_s);
    while (!fs::is_symlink(fs::symlink_status(link)) && Clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  bool linked() const { return fs::is_symlink(fs::symlink_status(link)); }
  /// Waits for the end, allowing `more_s` from now (FbnProcess counts from its start).
  ProcessEnd WaitFor(double more_s) {
    return process.Wait(Seconds(Clock::now() - started) + more_s);
  }

  static std::vector<std::string> Args(const fs::path& link_path,
                                       const std::vector<std::string>& more_args) {
    std::vector<std::string> args = {"b12-emulator", "--link", link_path.string()};
    args.insert(args.end(), more_args.begin(), more_args.end());
    return args;
  }

  Clock::time_point started = Clock::now();
  fs::path link;
  FbnProcess process;
};

/// The host end of the line: the pty slave through the link, raw, non-blocking.
class Host {
 public:
  explicit Host(const fs::path& link)
      : fd_(::open(link.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC)) {
    if (fd_ < 0) return;
    termios tio{};
    ::tcgetattr(fd_, &tio);
    ::cfmakeraw(&tio);
    ::tcsetattr(fd_, TCSANOW, &tio);
  }
  ~Host() {
    if (fd_ >= 0) ::close(fd_);
  }
  Host(const Host&) = delete;
  Host& operator=(const Host&) = delete;
  bool open() const { return fd_ >= 0; }
  int fd() const { return fd_; }

  /// Sends `command` and reads until `reply` has come (true) or kRoundTrip_s has passed.
  bool RoundTrip(const std::string& command, const std::string& reply) {
    if (::write(fd_, command.data(), command.size()) != static_cast<ssize_t>(command.size())) {
      return false;
    }
    std::string received;
    const auto give_up = Clock::now() + std::chrono::duration<double>(kRoundTrip_s);
    while (Clock::now() < give_up && received.find(reply) == std::string::npos) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0) continue;
      std::array<char, 4096> buffer{};
      const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
      if (n > 0) received.append(buffer.data(), static_cast<std::size_t>(n));
    }
    return received.find(reply) != std::string::npos;
  }

 private:
  int fd_ = -1;
};

/// kFloodChunkBytes of B12 commands, good and bad, seeded: queries, motions, halts, echo on and
/// off, a 1/256 s report period, watchdog re-arms, unknown mnemonics, arguments out of range,
/// overlong lines, lines without a terminator and binary bytes.
std::string FloodChunk() {
  const std::vector<std::string> commands = {"TV 600\r",
                                             "TA 1554\r",
                                             "RV 40\r",
                                             "T> 100\r",
                                             "R< 40\r",
                                             "T< 100\r",
                                             "TW\r",
                                             "RW\r",
                                             "BV\r",
                                             "BC\r",
                                             "CL\r",
                                             "BS\r",
                                             "UM 5\r",
                                             "TH\r",
                                             "RH\r",
                                             "KI\r",
                                             "FD\r",
                                             "HD\r",
                                             "SD A0A7A\r",
                                             "SP 1\r",
                                             "WD 1\r",
                                             "JD 1\r",
                                             "XX 12\r",
                                             "TV FFFFFFFFF\r",
                                             "UM 100\r",
                                             "T>\r",
                                             "RW 12 34\r",
                                             "\r\n\r\n",
                                             std::string(200, 'Q') + "\r",
                                             "TV 6",
                                             "\x01\xff\x7f\r"};
  std::mt19937_64 rng(kFloodSeed);
  std::uniform_int_distribution<std::size_t> pick(0, commands.size() - 1);
  std::string chunk;
  while (chunk.size() < kFloodChunkBytes) chunk += commands[pick(rng)];
  return chunk;
}

/// Writes the flood to the host end as fast as the line takes it until `stop`, reading and
/// discarding what comes back if `read_replies`.
class Flood {
 public:
  Flood(int fd, bool read_replies) : fd_(fd), read_replies_(read_replies) {
    thread_ = std::thread([this] { Run(); });
  }
  ~Flood() { Stop(); }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  std::int64_t bytes_sent() const { return sent_; }
  std::int64_t bytes_received() const { return received_; }

 private:
  void Run() {
    const std::string chunk = FloodChunk();
    std::size_t at = 0;
    std::array<char, 65536> buffer{};
    while (!stop_) {
      pollfd p{fd_, static_cast<short>(POLLOUT | (read_replies_ ? POLLIN : 0)), 0};
      if (::poll(&p, 1, 10) < 0 || (p.revents & (POLLERR | POLLNVAL)) != 0) break;
      if ((p.revents & POLLIN) != 0) {
        const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
        if (n > 0) received_ += n;
      }
      if ((p.revents & POLLOUT) != 0) {
        const ssize_t n = ::write(fd_, chunk.data() + at, chunk.size() - at);
        if (n > 0) {
          sent_ += n;
          at = (at + static_cast<std::size_t>(n)) % chunk.size();
        }
      }
      if ((p.revents & POLLHUP) != 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }

  int fd_;
  bool read_replies_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> sent_{0};
  std::atomic<std::int64_t> received_{0};
  std::thread thread_;
};

/// The commands the emulator reports having executed in its last line ("…; N commands …").
std::int64_t CommandsExecuted(const std::string& output) {
  std::smatch m;
  if (!std::regex_search(output, m, std::regex(R"(stopped; (\d+) commands)"))) return -1;
  return std::stoll(m[1].str());
}

/// Floods a running emulator for `flood_s`, sampling its memory; then SIGTERM, with the flood
/// still on: it must exit 0 within kStopWithin_s, its peak memory under kFloodMemory_MB, its link
/// gone, having executed the flood.
void FloodThenTerminate(double flood_s, bool read_replies, const std::string& name,
                        const std::vector<std::string>& more_args = {}) {
  const TestDir test_dir(name);
  const fs::path& dir = test_dir.path;
  const fs::path link = dir / "b12";
  Emulator emulator(link, more_args);
  ASSERT_TRUE(emulator.linked()) << emulator.process.Wait(0).Describe();
  Host host(link);
  ASSERT_TRUE(host.open()) << link;
  const pid_t pid = emulator.process.pid();
  const std::optional<double> start_MB = ProcStatus_MB(pid, "VmRSS");
  ASSERT_TRUE(start_MB.has_value());

  Flood flood(host.fd(), read_replies);
  double peak_MB = *start_MB;
  const auto flood_start = Clock::now();
  while (Seconds(Clock::now() - flood_start) < flood_s) {
    std::this_thread::sleep_for(std::chrono::duration<double>(kRssSamplePeriod_s));
    const std::optional<double> rss_MB = ProcStatus_MB(pid, "VmRSS");
    ASSERT_TRUE(rss_MB.has_value()) << "the emulator died under the flood";
    peak_MB = std::max(peak_MB, *rss_MB);
  }
  const std::optional<double> hwm_MB = ProcStatus_MB(pid, "VmHWM");
  ASSERT_TRUE(hwm_MB.has_value());
  peak_MB = std::max(peak_MB, *hwm_MB);

  const auto signalled = Clock::now();
  emulator.process.Signal(SIGTERM);
  const ProcessEnd end = emulator.WaitFor(2.0 * kStopWithin_s);
  const double stop_s = Seconds(Clock::now() - signalled);
  flood.Stop();
  const std::int64_t commands = CommandsExecuted(end.output);
  std::printf(
      "%s: %.0f s flood, %.1f MB sent, %.1f MB received; emulator RSS %.1f MB at start, peak "
      "%.1f MB; %lld commands executed; exit %d after SIGTERM in %.3f s\n",
      name.c_str(), flood_s, static_cast<double>(flood.bytes_sent()) / 1e6,
      static_cast<double>(flood.bytes_received()) / 1e6, *start_MB, peak_MB,
      static_cast<long long>(commands), end.exit_code, stop_s);

  EXPECT_FALSE(end.timed_out) << end.Describe();
  EXPECT_EQ(end.signal, 0) << end.Describe();
  EXPECT_EQ(end.exit_code, 0) << end.Describe();
  EXPECT_LT(stop_s, kStopWithin_s) << end.Describe();
  EXPECT_LT(peak_MB, kFloodMemory_MB);
  EXPECT_GT(static_cast<double>(commands), kMinCommandsPerSecond * flood_s) << end.output;
  if (read_replies && more_args.empty()) {
    EXPECT_GT(flood.bytes_received(), 0);
  }
  EXPECT_FALSE(fs::exists(fs::symlink_status(link))) << "the link outlived the emulator";
  EXPECT_TRUE(TreeListing(dir).empty());
}

TEST(Promise, Item12_EmulatorFloodBoundedAndStopsOnSigterm) {
  FloodThenTerminate(kFloodReading_s, /*read_replies=*/true, "item12_flood");
}

TEST(Promise, Item12_EmulatorFloodOfAHostThatNeverReadsIsBounded) {
  FloodThenTerminate(kFloodNotReading_s, /*read_replies=*/false, "item12_flood_unread");
}

// Every reply held back far longer than the flood: the queue of held-back bytes is the one that
// would grow; it keeps to its capacity.
TEST(Promise, Item12_EmulatorFloodWithRepliesHeldBackIsBounded) {
  FloodThenTerminate(kFloodNotReading_s, /*read_replies=*/true, "item12_flood_held_back",
                     {"--reply-delay", std::to_string(kHeldBack_s)});
}

// ---- items 2 and 11: what is at --link ----

/// What a path is, to tell it was left untouched: inode, type and, for a regular file, content.
struct Identity {
  bool exists = false;
  dev_t dev = 0;
  ino_t ino = 0;
  mode_t mode = 0;
  dev_t rdev = 0;
  std::string content;  ///< of a regular file; a symlink's target
  bool operator==(const Identity&) const = default;
};

Identity IdentityOf(const fs::path& path) {
  Identity id;
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return id;
  id = {true, st.st_dev, st.st_ino, st.st_mode, st.st_rdev, ""};
  if (S_ISREG(st.st_mode)) {
    std::ifstream in(path, std::ios::binary);
    id.content.assign(std::istreambuf_iterator<char>(in), {});
  } else if (S_ISLNK(st.st_mode)) {
    id.content = fs::read_symlink(path).string();
  }
  return id;
}

/// fbn b12-emulator --link LINK must exit 2 at once, naming LINK and `what` is there, and leave
/// LINK and the folder `dir` exactly as they were.
void ExpectRefused(const fs::path& dir, const fs::path& link, const std::string& what) {
  const Identity before = IdentityOf(link);
  const std::set<std::string> tree_before = TreeListing(dir);
  const ProcessEnd end = RunFbnLimited({"b12-emulator", "--link", link.string()});
  std::printf("--link %s (%s): %s", link.c_str(), what.c_str(), end.Describe().c_str());
  EXPECT_EQ(end.exit_code, 2) << end.Describe();
  EXPECT_EQ(end.signal, 0) << end.Describe();
  EXPECT_LT(end.wall_time_s, kPromiseTime_s) << end.Describe();
  EXPECT_LT(end.peak_rss_MB, kPromiseMemory_MB) << end.Describe();
  EXPECT_NE(end.output.find(link.string()), std::string::npos) << end.output;
  EXPECT_NE(end.output.find(what), std::string::npos) << end.output;
  EXPECT_EQ(end.output.find("internal error"), std::string::npos) << end.output;
  EXPECT_TRUE(IdentityOf(link) == before) << link << " was changed";
  EXPECT_EQ(TreeListing(dir), tree_before);
}

TEST(Promise, Item02_EmulatorKeepsTheUsersFileAtLink) {
  const TestDir test_dir("item02_file");
  const fs::path& dir = test_dir.path;
  const fs::path link = dir / "f";
  std::ofstream(link) << "data\n";
  ExpectRefused(dir, link, "a regular file (5 bytes)");
  // A relative path from the folder itself, as in the report: echo data > f; ... --link f.
  const ProcessEnd end = RunFbnLimited({"b12-emulator", "--link", "f"}, 2.0 * kPromiseTime_s, dir);
  EXPECT_EQ(end.exit_code, 2) << end.Describe();
  EXPECT_NE(end.output.find("--link f: there is a regular file"), std::string::npos) << end.output;
  EXPECT_EQ(IdentityOf(link).content, "data\n");
}

TEST(Promise, Item02_EmulatorKeepsAFifoAtLink) {
  const TestDir test_dir("item02_fifo");
  const fs::path& dir = test_dir.path;
  const fs::path link = dir / "fifo";
  ASSERT_EQ(::mkfifo(link.c_str(), 0600), 0);
  ExpectRefused(dir, link, "a FIFO");
}

TEST(Promise, Item02_EmulatorKeepsADeviceNodeAtLink) {
  const TestDir test_dir("item02_device");
  const fs::path& dir = test_dir.path;
  const fs::path link = dir / "null";
  constexpr unsigned kNullMajor = 1;  // /dev/null's numbers
  constexpr unsigned kNullMinor = 3;
  if (::mknod(link.c_str(), S_IFCHR | 0600, makedev(kNullMajor, kNullMinor)) != 0) {
    GTEST_SKIP() << "mknod of a character device failed (" << std::strerror(errno)
                 << "): needs root";
  }
  ExpectRefused(dir, link, "a character device");
}

TEST(Promise, Item02_EmulatorKeepsAUsersSymlinkAtLink) {
  const TestDir test_dir("item02_symlink");
  const fs::path& dir = test_dir.path;
  std::ofstream(dir / "notes.txt") << "mine\n";
  const fs::path link = dir / "tty";
  fs::create_symlink("notes.txt", link);
  ExpectRefused(dir, link, "a symbolic link to notes.txt");
  EXPECT_EQ(IdentityOf(dir / "notes.txt").content, "mine\n");
}

TEST(Promise, Item11_EmulatorLinkOntoAFolderIsBadInput) {
  const TestDir test_dir("item11_folder");
  const fs::path& dir = test_dir.path;
  const fs::path link = dir / "empty";
  fs::create_directory(link);
  ExpectRefused(dir, link, "a folder");
}

TEST(Promise, Item11_EmulatorLinkInAMissingFolderIsBadInput) {
  const TestDir test_dir("item11_missing");
  const fs::path& dir = test_dir.path;
  const fs::path link = dir / "no_such_folder" / "b12";
  ExpectRefused(dir, link, "its folder " + (dir / "no_such_folder").string() + " does not exist");
}

TEST(Promise, Item02_EmulatorRefusesTheLinkOfALiveEmulator) {
  const TestDir test_dir("item02_live");
  const fs::path& dir = test_dir.path;
  const fs::path link = dir / "b12";
  Emulator first(link);
  ASSERT_TRUE(first.linked()) << first.process.Wait(0).Describe();
  ExpectRefused(dir, link, "another b12-emulator's (in use)");
  Host host(link);
  ASSERT_TRUE(host.open());
  EXPECT_TRUE(host.RoundTrip("UM 7\r", "UM 7")) << "the first emulator lost its line";
  first.process.Signal(SIGTERM);
  const ProcessEnd end = first.WaitFor(kPromiseTime_s);
  EXPECT_EQ(end.exit_code, 0) << end.Describe();
  EXPECT_FALSE(fs::exists(fs::symlink_status(link)));
}

TEST(Promise, Item02_EmulatorReplacesTheStaleLinkOfAKilledEmulator) {
  const TestDir test_dir("item02_stale");
  const fs::path& dir = test_dir.path;
  const fs::path link = dir / "b12";
  {
    Emulator killed(link);
    ASSERT_TRUE(killed.linked()) << killed.process.Wait(0).Describe();
    killed.process.Signal(SIGKILL);
    EXPECT_EQ(killed.WaitFor(kPromiseTime_s).signal, SIGKILL);
  }
  ASSERT_TRUE(fs::is_symlink(fs::symlink_status(link))) << "SIGKILL leaves the link behind";
  if (fs::exists(link)) {
    GTEST_SKIP() << "the killed emulator's pty " << fs::read_symlink(link)
                 << " was taken by another process at once: its link is not stale";
  }

  Emulator next(link);
  const auto give_up = Clock::now() + std::chrono::duration<double>(kEmulatorStart_s);
  while (!fs::exists(link) && Clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(fs::exists(link)) << "the link must point at the new emulator's pty; "
                                << next.process.Wait(0).Describe();
  {
    Host host(link);
    ASSERT_TRUE(host.open());
    EXPECT_TRUE(host.RoundTrip("UM 7\r", "UM 7")) << "no answer through the replaced link";
  }
  EXPECT_EQ(Names(dir), std::set<std::string>{"b12"}) << "no temporary name left";
  next.process.Signal(SIGTERM);
  const ProcessEnd end = next.WaitFor(kPromiseTime_s);
  EXPECT_EQ(end.exit_code, 0) << end.Describe();
  EXPECT_TRUE(TreeListing(dir).empty()) << "the link is removed on exit";
}

}  // namespace
}  // namespace fbn::test
