#include "robot/b12_emulator/b12_emulator.h"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <mutex>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <thread>

#include "robot/b12/b12_protocol.h"

namespace fbn::robot {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kTicksPerSecond = 256.0;  ///< the base's time unit is 1/256 s
constexpr std::uint16_t kNoBumps = 0xFFFF;
constexpr std::uint32_t kReportPositionOffset = 32768;
constexpr double kCountsPerReportPositionUnit = 256.0;
constexpr std::uint16_t kStatusBusy = 0x01;       ///< emulator convention, docs/b12.md
constexpr std::uint16_t kStatusNegative = 0x100;  ///< [S2]
constexpr std::uint32_t kBatteryDeciVolts = 120;  ///< 12.0 V
constexpr std::uint32_t kBatteryDeciAmps = 10;    ///< 1.0 A
/// Longest the loop sleeps in poll; bounds how late a step, a report or the watchdog can be.
constexpr auto kLoopPoll = std::chrono::milliseconds(2);
/// At most this many physics steps per turn of the loop, so a stalled machine catches up
/// gradually instead of freezing the line.
constexpr int kMaxStepsPerTurn = 240;

/// Report items of SD's mask [S3 mcpStatus.h], in the base's order.
struct ReportItem {
  const char* tag;
  std::uint32_t bit;
};
constexpr std::array<ReportItem, 9> kReportItems = {{{"CLK", 1u << 1},
                                                     {"BBS", 1u << 3},
                                                     {"BPX", 1u << 4},
                                                     {"BPY", 1u << 5},
                                                     {"TPH", 1u << 6},
                                                     {"TVE", 1u << 9},
                                                     {"TSF", 1u << 11},
                                                     {"RVE", 1u << 17},
                                                     {"RSF", 1u << 19}}};

std::string Hex(const char* tag, std::uint32_t value, int digits) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%s %0*X", tag, digits, value);
  return buffer;
}

std::uint32_t Wrap32(double counts) {
  return static_cast<std::uint32_t>(static_cast<std::int64_t>(std::llround(counts)));
}
std::uint16_t Clamp16(double value) {
  return static_cast<std::uint16_t>(std::clamp(std::llround(std::abs(value)), 0LL, 0xFFFFLL));
}

/// A garbage byte: anything but CR, LF, the prompt '*' and the message mark '%'.
char GarbageByte(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> byte(0, 255);
  while (true) {
    const char c = static_cast<char>(byte(rng));
    if (c != '\r' && c != '\n' && c != '*' && c != '%') return c;
  }
}

/// Appends to a bounded history: the oldest goes once it holds kB12EventHistory.
template <typename T>
void PushBounded(std::deque<T>& history, T value) {
  if (history.size() >= kB12EventHistory) history.pop_front();
  history.push_back(std::move(value));
}

// ---- the link ----

/// What lstat finds at a --link path; never follows a symlink.
struct PathFound {
  enum Kind { kAbsent, kStaleLink, kLiveLink, kOther } kind = kAbsent;
  std::string what;  ///< "a regular file (5 bytes)", "a link to the live pty /dev/pts/3", …
  struct stat st {};
};

/// True for "/dev/pts/N", the only kind of target the emulator's links have.
bool IsPtyPath(const std::string& target) {
  constexpr std::string_view kPrefix = "/dev/pts/";
  if (target.size() <= kPrefix.size() || target.compare(0, kPrefix.size(), kPrefix) != 0) {
    return false;
  }
  return std::all_of(target.begin() + static_cast<std::ptrdiff_t>(kPrefix.size()), target.end(),
                     [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; });
}

std::string ReadLink(const std::string& path) {
  std::array<char, 4096> buffer{};
  const ssize_t n = ::readlink(path.c_str(), buffer.data(), buffer.size() - 1);
  return n < 0 ? std::string() : std::string(buffer.data(), static_cast<std::size_t>(n));
}

/// A symlink to a pty that is gone, or to `own_pty` (the pty was freed and is ours now), is
/// stale; to another pty that exists, live.
PathFound DescribeSymlink(const std::string& path, const struct stat& st,
                          const std::string& own_pty) {
  PathFound found{PathFound::kOther, "", st};
  const std::string target = ReadLink(path);
  if (!IsPtyPath(target)) {
    found.what = "a symbolic link to " + target + " (not an emulator's)";
    return found;
  }
  struct stat target_st {};
  if (target == own_pty || (::stat(target.c_str(), &target_st) != 0 && errno == ENOENT)) {
    found.kind = PathFound::kStaleLink;
    found.what = "a stale link to " + target + " (its emulator is gone)";
  } else {
    found.kind = PathFound::kLiveLink;
    found.what = "a link to the live pty " + target + ", another b12-emulator's (in use)";
  }
  return found;
}

PathFound Inspect(const std::string& path, const std::string& own_pty) {
  PathFound found;
  if (::lstat(path.c_str(), &found.st) != 0) {
    const int err = errno;
    found.kind = err == ENOENT ? PathFound::kAbsent : PathFound::kOther;
    found.what = err == ENOENT
                     ? "nothing"
                     : "something lstat cannot see (" + std::string(std::strerror(err)) + ")";
    return found;
  }
  const mode_t mode = found.st.st_mode;
  found.kind = PathFound::kOther;
  if (S_ISLNK(mode)) return DescribeSymlink(path, found.st, own_pty);
  if (S_ISREG(mode)) {
    found.what = "a regular file (" + std::to_string(found.st.st_size) + " bytes)";
  } else if (S_ISDIR(mode)) {
    found.what = "a folder";
  } else if (S_ISFIFO(mode)) {
    found.what = "a FIFO";
  } else if (S_ISCHR(mode)) {
    found.what = "a character device";
  } else if (S_ISBLK(mode)) {
    found.what = "a block device";
  } else if (S_ISSOCK(mode)) {
    found.what = "a socket";
  } else {
    found.what = "a file of unknown type";
  }
  return found;
}

bool SameFile(const struct stat& a, const struct stat& b) {
  return a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

std::string LinkRefusal(const std::string& path, const std::string& what) {
  return "--link " + path + ": there is " + what +
         "; b12-emulator makes its link only where nothing is or over a stale link of its own, "
         "and leaves this untouched: remove it or choose another path";
}

/// The error for symlink(2) failing with `err` at `path` other than EEXIST: B12LinkError for
/// what the path's user can fix, runtime_error otherwise.
[[noreturn]] void ThrowLinkFailure(const std::string& path, int err) {
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  const std::string where = "--link " + path + ": cannot make the link: ";
  switch (err) {
    case ENOENT: {
      struct stat folder_st {};
      if (!folder.empty() && ::stat(folder.c_str(), &folder_st) != 0) {
        throw B12LinkError(where + "its folder " + folder.string() + " does not exist");
      }
      throw B12LinkError(where + std::strerror(err));
    }
    case ENOTDIR:
      throw B12LinkError(where + "part of " + folder.string() + " is not a folder");
    case EACCES:
    case EPERM:
    case EROFS:
    case ENAMETOOLONG:
    case ELOOP:
      throw B12LinkError(where + std::strerror(err));
    default:
      throw std::runtime_error(where + std::strerror(err));
  }
}

/// A name beside `path` for a link under construction: same folder, so rename is atomic.
std::string TemporaryBeside(const std::string& path) {
  static std::atomic<unsigned> serial{0};
  const std::filesystem::path p(path);
  const std::string name = "." + p.filename().string() + ".b12-emulator-" +
                           std::to_string(::getpid()) + "-" + std::to_string(serial++);
  return (p.parent_path() / name).string();
}

/// Replaces the stale link `stale` found at `path` with a link to `target`, atomically: the new
/// link is made beside it and exchanged with what is at `path`; if that is no longer the stale
/// link (replaced meanwhile), it is exchanged back and nothing is lost.
void ReplaceStaleLink(const std::string& target, const std::string& path, const PathFound& stale) {
  const std::string temporary = TemporaryBeside(path);
  if (::symlink(target.c_str(), temporary.c_str()) != 0) ThrowLinkFailure(temporary, errno);
  if (::renameat2(AT_FDCWD, temporary.c_str(), AT_FDCWD, path.c_str(), RENAME_EXCHANGE) != 0) {
    const int err = errno;
    ::unlink(temporary.c_str());
    throw B12LinkError(LinkRefusal(path, stale.what) +
                       " (it cannot be replaced atomically here: " + std::strerror(err) + ")");
  }
  struct stat swapped {};
  if (::lstat(temporary.c_str(), &swapped) == 0 && SameFile(swapped, stale.st)) {
    ::unlink(temporary.c_str());
    return;
  }
  // Something else came in meanwhile: give it its place back.
  if (::renameat2(AT_FDCWD, temporary.c_str(), AT_FDCWD, path.c_str(), RENAME_EXCHANGE) != 0) {
    throw std::runtime_error("--link " + path +
                             ": changed while its stale link was replaced; "
                             "what came in is now at " +
                             temporary + ": " + std::strerror(errno));
  }
  ::unlink(temporary.c_str());
  throw B12LinkError("--link " + path + ": changed while its stale link was replaced; left as is");
}

/// Makes `path` a symlink to `target` where nothing is or over a stale link; returns its
/// identity (for removing it later only if it is still this one). Throws B12LinkError.
struct stat MakeLink(const std::string& target, const std::string& path) {
  constexpr int kAttempts = 3;  // what was there may vanish between symlink(2) and lstat(2)
  for (int attempt = 1;; ++attempt) {
    if (::symlink(target.c_str(), path.c_str()) == 0) break;
    const int err = errno;
    if (err != EEXIST) ThrowLinkFailure(path, err);
    const PathFound found = Inspect(path, target);
    if (found.kind == PathFound::kAbsent && attempt < kAttempts) continue;
    if (found.kind != PathFound::kStaleLink) throw B12LinkError(LinkRefusal(path, found.what));
    ReplaceStaleLink(target, path, found);
    break;
  }
  struct stat made {};
  if (::lstat(path.c_str(), &made) != 0) {
    throw std::runtime_error("--link " + path +
                             ": the link vanished as it was made: " + std::strerror(errno));
  }
  return made;
}

/// Removes the link at `path` if it is still the one made (same inode, same target).
void RemoveOwnLink(const std::string& path, const struct stat& made, const std::string& target) {
  struct stat now {};
  if (::lstat(path.c_str(), &now) != 0 || !S_ISLNK(now.st_mode) || !SameFile(now, made)) return;
  if (ReadLink(path) != target) return;
  ::unlink(path.c_str());
}

}  // namespace

std::string ValidateB12FaultOptions(const B12FaultOptions& f) {
  std::ostringstream out;
  auto probability = [&](const char* key, double p) {
    if (!(p >= 0.0 && p <= 1.0)) out << key << ": " << p << ": must be in [0, 1]\n";
  };
  if (!(std::isfinite(f.reply_delay_s) && f.reply_delay_s >= 0.0)) {
    out << "reply_delay_s: " << f.reply_delay_s << ": must be a finite number >= 0\n";
  }
  if (f.corrupt_every_nth_report < 0) {
    out << "corrupt_every_nth_report: " << f.corrupt_every_nth_report << ": must be >= 0\n";
  }
  if (f.truncate_every_nth_report < 0) {
    out << "truncate_every_nth_report: " << f.truncate_every_nth_report << ": must be >= 0\n";
  }
  probability("drop_probability", f.drop_probability);
  probability("garbage_probability", f.garbage_probability);
  if (std::isnan(f.close_line_at_s) || std::isnan(f.line_down_s)) {
    out << "close_line_at_s, line_down_s: must be numbers\n";
  }
  std::string text = out.str();
  if (!text.empty()) text.pop_back();
  return text;
}

struct B12Emulator::Impl {
  Impl(const sim::Scene& scene, const B12EmulatorOptions& opts)
      : options(opts), world(scene), start_W(scene.robot.start), last_truth_W(scene.robot.start) {
    if (!ValidateB12Config(opts.config).empty()) {
      throw std::invalid_argument("b12 emulator: " + ValidateB12Config(opts.config));
    }
    SetFaults(opts.faults);
    OpenPty();
  }
  ~Impl() {
    ClosePty();
    RemoveLink();
  }

  void OpenPty() {
    int master = -1;
    int slave = -1;
    char name[256] = {};
    if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) {
      throw std::runtime_error(std::string("openpty: ") + std::strerror(errno));
    }
    termios tio{};
    ::tcgetattr(slave, &tio);
    ::cfmakeraw(&tio);
    ::cfsetispeed(&tio, B19200);
    ::cfsetospeed(&tio, B19200);
    ::tcsetattr(slave, TCSANOW, &tio);
    ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
    ::fcntl(master, F_SETFD, FD_CLOEXEC);
    ::fcntl(slave, F_SETFD, FD_CLOEXEC);
    master_fd = master;
    // The emulator keeps the slave open too, so the master never sees a hang-up while the host
    // reconnects.
    slave_fd = slave;
    slave_name = name;
    if (!options.link_path.empty()) {
      try {
        link_made = MakeLink(slave_name, options.link_path);
      } catch (...) {
        ClosePty();
        throw;
      }
    }
  }
  void ClosePty() {
    if (master_fd >= 0) ::close(master_fd);
    if (slave_fd >= 0) ::close(slave_fd);
    master_fd = slave_fd = -1;
  }
  /// Removes the link if it is still the one OpenPty made.
  void RemoveLink() {
    if (!link_made) return;
    RemoveOwnLink(options.link_path, *link_made, slave_name);
    link_made.reset();
  }

  void SetFaults(const B12FaultOptions& faults) {
    const std::string problems = ValidateB12FaultOptions(faults);
    if (!problems.empty()) throw std::invalid_argument("b12 emulator faults: " + problems);
    options.faults = faults;
    rng.seed(faults.seed);
    if (line_down_since_s && faults.close_line_at_s < 0.0) {
      // The cut a previous schedule made ends with it: the line comes back now.
      line_down_since_s.reset();
      if (master_fd < 0) OpenPty();
    }
  }

  /// The bytes as the faulty line delivers them: some dropped, garbage after some LFs.
  std::string Mangle(const std::string& bytes) {
    const B12FaultOptions& f = options.faults;
    if (f.drop_probability <= 0.0 && f.garbage_probability <= 0.0) return bytes;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::uniform_int_distribution<int> garbage_length(1, kMaxGarbageBytes);
    std::string out;
    for (char c : bytes) {
      if (f.drop_probability > 0.0 && unit(rng) < f.drop_probability) continue;
      out.push_back(c);
      if (c == '\n' && f.garbage_probability > 0.0 && unit(rng) < f.garbage_probability) {
        for (int n = garbage_length(rng); n > 0; --n) out.push_back(GarbageByte(rng));
      }
    }
    return out;
  }

  void CutLine() {
    ClosePty();
    command.clear();
    RemoveLink();
    PushBounded(line_cuts, Now_s());
    ++counters.line_cuts;
  }

  /// close_line_at_s and line_down_s, checked every turn.
  void ScheduledLineFaults(double now_s) {
    const B12FaultOptions& f = options.faults;
    if (f.close_line_at_s < 0.0) return;
    if (!line_down_since_s && master_fd >= 0 && now_s >= f.close_line_at_s) {
      CutLine();
      line_down_since_s = now_s;
    } else if (line_down_since_s && f.line_down_s >= 0.0 &&
               now_s >= *line_down_since_s + f.line_down_s && master_fd < 0) {
      try {
        OpenPty();
        options.faults.close_line_at_s = -1.0;  // done: one cut per SetFaults
        line_down_since_s.reset();
      } catch (const std::runtime_error&) {
        // No pty to be had just now: the next turn tries again.
      }
    }
  }

  double Now_s() const { return std::chrono::duration<double>(Clock::now() - start).count(); }

  // ---- the log ----
  static std::size_t LogCharge(const B12LogEntry& entry) {
    return sizeof(B12LogEntry) + entry.bytes.size();
  }
  void Log(B12LogEntry entry) {
    if (entry.bytes.empty()) return;
    log_charge += LogCharge(entry);
    log.push_back(std::move(entry));
    while (log_charge > kB12LogCapacityBytes && log.size() > 1) {
      log_charge -= LogCharge(log.front());
      log.pop_front();
      ++counters.log_entries_discarded;
    }
  }

  // ---- host-bound output ----
  struct Pending {
    double due_s;
    std::string bytes;
  };
  static std::size_t OutboxCharge(const std::string& bytes) {
    return sizeof(Pending) + bytes.size();
  }

  /// Queues bytes for the host. Without a reply delay everything is due at once and joins one
  /// chunk; held-back bytes beyond kB12HeldBackCapacityBytes are dropped.
  void Send(const std::string& bytes) {
    const double delay_s = options.faults.reply_delay_s;
    if (delay_s <= 0.0 && !outbox.empty() && outbox.back().due_s <= Now_s()) {
      if (outbox_charge + bytes.size() > kB12HeldBackCapacityBytes) return Drop(bytes.size());
      outbox.back().bytes += bytes;
      outbox_charge += bytes.size();
      return;
    }
    if (outbox_charge + OutboxCharge(bytes) > kB12HeldBackCapacityBytes) return Drop(bytes.size());
    outbox.push_back({Now_s() + delay_s, bytes});
    outbox_charge += OutboxCharge(bytes);
  }
  void SendLine(const std::string& line) { Send(line + "\r\n"); }
  void Drop(std::size_t bytes) {
    counters.bytes_to_host_dropped += static_cast<std::int64_t>(bytes);
  }

  /// Writes what is due; what the pty does not take now is lost, as on a line without flow
  /// control.
  void Flush() {
    const double now = Now_s();
    std::string written;
    while (!outbox.empty() && (master_fd < 0 || outbox.front().due_s <= now)) {
      const std::string bytes = master_fd < 0 ? outbox.front().bytes : Mangle(outbox.front().bytes);
      const std::size_t done = master_fd < 0 ? 0 : WriteSome(bytes);
      written.append(bytes, 0, done);
      Drop(bytes.size() - done);
      outbox_charge -= OutboxCharge(outbox.front().bytes);
      outbox.pop_front();
    }
    counters.bytes_to_host += static_cast<std::int64_t>(written.size());
    Log({now, false, std::move(written)});
  }
  /// Writes as much of `bytes` as the pty takes without blocking; returns how much.
  std::size_t WriteSome(const std::string& bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(master_fd, bytes.data() + done, bytes.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
      } else if (n < 0 && errno == EINTR) {
        continue;
      } else {
        break;  // full (EAGAIN) or gone
      }
    }
    return done;
  }

  // ---- host → base ----
  /// Reads at most kB12ReadPerTurnBytes and executes the commands completed.
  void Receive() {
    if (master_fd < 0) return;
    std::array<char, kB12ReadPerTurnBytes> buffer{};
    ssize_t n = 0;
    do {
      n = ::read(master_fd, buffer.data(), buffer.size());
    } while (n < 0 && errno == EINTR);
    if (n <= 0) return;
    const double read_s = Now_s();
    std::string bytes(buffer.data(), static_cast<std::size_t>(n));
    counters.bytes_from_host += n;
    for (char c : bytes) {
      if (c == '\r' || c == '\n') {
        if (!command.empty()) Execute(command);
        command.clear();
      } else if (command.size() < kB12MaxCommandLength) {
        command.push_back(c);
      }
    }
    Log({read_s, true, std::move(bytes)});
  }

  double CountsPerRad() const {
    return options.config.rotate_counts_per_rev / (2.0 * std::numbers::pi);
  }
  double CountsPerM() const { return options.config.translate_counts_per_m; }

  void Execute(const std::string& line) {
    ++counters.commands;
    if (!half_duplex) SendLine(line);
    std::string mnemonic = line.substr(0, 2);
    for (char& c : mnemonic) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    const std::optional<int> bits = b12::ArgumentBits(mnemonic);
    std::optional<std::uint32_t> argument;
    bool ok = bits.has_value();
    if (ok && line.size() > 2) {
      const std::string rest = line.substr(2);
      const std::size_t first = rest.find_first_not_of(' ');
      if (first != std::string::npos) {
        char* end = nullptr;
        errno = 0;
        const unsigned long long v = std::strtoull(rest.c_str() + first, &end, 16);
        ok = errno == 0 && end != rest.c_str() + first && *end == '\0' &&
             (*bits == 32 ? v <= 0xFFFFFFFFull : v < (1ull << *bits));
        if (ok) argument = static_cast<std::uint32_t>(v);
      }
    }
    if (ok && *bits > 0 && !argument) ok = false;
    if (!ok) {
      ++counters.rejected_commands;
      Send("*");
      return;
    }
    Apply(mnemonic, argument.value_or(0));
    Send("*");
  }

  void Apply(const std::string& m, std::uint32_t arg) {
    const double a = static_cast<double>(arg);
    if (m == "HD")
      half_duplex = true;
    else if (m == "FD")
      half_duplex = false;
    else if (m == "TV")
      world.SetTranslateVelocity(a / CountsPerM());
    else if (m == "TA")
      world.SetTranslateAcceleration(a / CountsPerM());
    else if (m == "RV")
      world.SetRotateVelocity(a / CountsPerRad());
    else if (m == "RA")
      world.SetRotateAcceleration(a / CountsPerRad());
    else if (m == "T>")
      world.TranslateRelative(a / CountsPerM());
    else if (m == "T<")
      world.TranslateRelative(-a / CountsPerM());
    else if (m == "R>")
      world.RotateRelative(-a / CountsPerRad());
    else if (m == "R<")
      world.RotateRelative(a / CountsPerRad());
    else if (m == "T+")
      world.RunTranslate(world.translate_velocity_limit_mps());
    else if (m == "T-")
      world.RunTranslate(-world.translate_velocity_limit_mps());
    else if (m == "R+")
      world.RunRotate(-world.rotate_velocity_limit_radps());
    else if (m == "R-")
      world.RunRotate(world.rotate_velocity_limit_radps());
    else if (m == "TH") {
      world.HaltTranslate();
      Halted(Now_s(), m);
    } else if (m == "RH") {
      world.HaltRotate();
      Halted(Now_s(), m);
    } else if (m == "KI") {
      world.Halt();
      Halted(Now_s(), m);
    } else if (m == "TW")
      SendLine(Hex("TW", TranslateCounts(), 8));
    else if (m == "RW")
      SendLine(Hex("RW", RotateCounts(), 8));
    else if (m == "CL")
      SendLine(Hex("CL", Clock32(), 8));
    else if (m == "BV")
      SendLine(Hex("BV", kBatteryDeciVolts, 2));
    else if (m == "BC")
      SendLine(Hex("BC", kBatteryDeciAmps, 2));
    else if (m == "BS")
      SendLine(Hex("BS", BumpBits(world.bump_mask()), 4));
    else if (m == "UM")
      SendLine(Hex("UM", arg, 1));
    else if (m == "SD")
      report_mask = arg;
    else if (m == "SP") {
      report_period_s = a / kTicksPerSecond;
      next_report_s = Now_s() + report_period_s;
    } else if (m == "WD") {
      watchdog_period_s = a / kTicksPerSecond;
      last_watchdog_s = Now_s();
      watchdog_armed = arg != 0;
    }
    // Everything else the base knows (JD, BE, LP, …) is accepted and has no effect here.
  }

  void Halted(double time_s, const std::string& cause) {
    PushBounded(halts, B12HaltEvent{time_s, cause});
    ++counters.halts;
  }

  std::uint32_t TranslateCounts() const {
    return Wrap32(world.translate_counter_m() * CountsPerM());
  }
  /// The base counts clockwise positive.
  std::uint32_t RotateCounts() const {
    return Wrap32(-world.rotate_counter_rad() * CountsPerRad());
  }
  std::uint32_t Clock32() const { return Wrap32(Now_s() * kTicksPerSecond); }
  static std::uint16_t BumpBits(std::uint8_t closed) {
    return static_cast<std::uint16_t>(kNoBumps & ~static_cast<std::uint16_t>(closed));
  }

  void SendReport() {
    const sim::Pose2 odo = world.odometry_pose();
    auto position = [&](double d_m) {
      return static_cast<std::uint16_t>((static_cast<std::int64_t>(std::llround(
                                             d_m * CountsPerM() / kCountsPerReportPositionUnit)) +
                                         kReportPositionOffset) &
                                        0xFFFF);
    };
    auto status = [](bool busy, double velocity) {
      return static_cast<std::uint16_t>((busy ? kStatusBusy : 0) |
                                        (velocity < 0 ? kStatusNegative : 0));
    };
    const double rotate_cw_radps = -world.rotate_velocity_radps();
    ++reports_sent;
    const B12FaultOptions& faults = options.faults;
    const bool corrupt =
        faults.corrupt_every_nth_report > 0 && reports_sent % faults.corrupt_every_nth_report == 0;
    const bool truncate = faults.truncate_every_nth_report > 0 &&
                          reports_sent % faults.truncate_every_nth_report == 0;
    std::string out;
    for (const ReportItem& item : kReportItems) {
      if ((report_mask & item.bit) == 0) continue;
      const std::string tag = item.tag;
      std::uint32_t value = 0;
      int digits = 4;
      if (tag == "CLK") {
        value = Clock32();
        digits = 8;
      } else if (tag == "BBS") {
        value = BumpBits(static_cast<std::uint8_t>(latched_bumps | world.bump_mask()));
        latched_bumps = 0;
      } else if (tag == "BPX") {
        value = position(odo.x_m - start_W.x_m);
      } else if (tag == "BPY") {
        value = position(odo.y_m - start_W.y_m);
      } else if (tag == "TPH") {
        value = RotateCounts() & 0xFFFF;
      } else if (tag == "TVE") {
        value = Clamp16(world.translate_velocity_mps() * CountsPerM());
      } else if (tag == "TSF") {
        value = status(world.translating(), world.translate_velocity_mps());
      } else if (tag == "RVE") {
        value = Clamp16(rotate_cw_radps * CountsPerRad());
      } else if (tag == "RSF") {
        value = status(world.rotating(), rotate_cw_radps);
      }
      std::string line = Hex(item.tag, value, digits);
      if (corrupt && tag == "TPH") line.back() = '#';
      if (truncate && tag == "RSF") continue;
      out += line + "\r\n";
    }
    if (!out.empty()) Send(out);
  }

  /// One turn of the loop; returns how long it may sleep.
  void Turn() {
    {
      std::lock_guard lock(mutex);
      const double now_s = Now_s();
      ScheduledLineFaults(now_s);
      for (int i = 0; i < kMaxStepsPerTurn && world.time_s() + world.step_s() <= now_s; ++i) {
        if (const std::optional<sim::BumpEvent> bump = world.Step()) {
          latched_bumps = static_cast<std::uint8_t>(latched_bumps | (1u << bump->switch_index));
        }
      }
      TrackPath();
      // What the host sent while this loop was late is read before the watchdog is judged: a
      // base reads its line as the bytes come, so a WD in the buffer was in time.
      Receive();
      if (watchdog_armed && now_s > last_watchdog_s + watchdog_period_s) {
        world.Halt();
        watchdog_armed = false;
        PushBounded(watchdog_firings, now_s);
        ++counters.watchdog_firings;
        Halted(now_s, "WD");
        SendLine("%WDT motors stopped");
      }
      if (report_period_s > 0.0 && report_mask != 0 && now_s >= next_report_s) {
        SendReport();
        next_report_s += report_period_s;
        if (next_report_s < now_s) next_report_s = now_s + report_period_s;
      }
      Flush();
    }
    int fd = -1;
    {
      std::lock_guard lock(mutex);
      fd = master_fd;
    }
    if (fd < 0) {
      std::this_thread::sleep_for(kLoopPoll);
      return;
    }
    pollfd p{fd, POLLIN, 0};
    ::poll(&p, 1, static_cast<int>(kLoopPoll.count()));
    if ((p.revents & POLLIN) != 0) {
      std::lock_guard lock(mutex);
      Receive();
      Flush();
    }
  }

  // Adds the base's true motion since the last turn to the path length.
  void TrackPath() {
    const sim::Pose2 p = world.ground_truth_pose();
    path_length_m += std::hypot(p.x_m - last_truth_W.x_m, p.y_m - last_truth_W.y_m);
    last_truth_W = p;
  }

  void Loop(const std::atomic<bool>& stop_flag) {
    while (!stop_flag.load()) Turn();
  }

  B12EmulatorOptions options;
  sim::World world;
  sim::Pose2 start_W;
  sim::Pose2 last_truth_W;     ///< the true pose at the last turn
  double path_length_m = 0.0;  ///< the true path so far
  Clock::time_point start = Clock::now();
  int master_fd = -1;
  int slave_fd = -1;
  std::string slave_name;

  std::optional<struct stat> link_made;  ///< the link OpenPty made, while it is there

  mutable std::mutex mutex;
  std::deque<B12LogEntry> log;
  std::size_t log_charge = 0;  ///< LogCharge of the entries in log
  std::deque<Pending> outbox;
  std::size_t outbox_charge = 0;  ///< OutboxCharge of the chunks in outbox
  B12LineCounters counters;
  std::string command;
  bool half_duplex = false;
  std::uint32_t report_mask = 0;
  double report_period_s = 0.0;
  double next_report_s = 0.0;
  bool watchdog_armed = false;
  double watchdog_period_s = 0.0;
  double last_watchdog_s = -1.0;
  std::deque<double> watchdog_firings;
  std::deque<B12HaltEvent> halts;
  std::deque<double> line_cuts;
  std::mt19937_64 rng;
  std::optional<double> line_down_since_s;  ///< set while a scheduled cut holds the line down
  std::uint8_t latched_bumps = 0;
  long reports_sent = 0;

  std::atomic<bool> stop{false};
  std::thread thread;
};

B12Emulator::B12Emulator(const sim::Scene& scene, const B12EmulatorOptions& options)
    : impl_(std::make_unique<Impl>(scene, options)) {}

B12Emulator::~B12Emulator() { Stop(); }

void B12Emulator::Start() {
  if (impl_->thread.joinable()) return;
  impl_->stop = false;
  impl_->thread = std::thread([this] { impl_->Loop(impl_->stop); });
}

void B12Emulator::Stop() {
  impl_->stop = true;
  if (impl_->thread.joinable()) impl_->thread.join();
}

void B12Emulator::Run(const std::atomic<bool>& stop) { impl_->Loop(stop); }

std::string B12Emulator::slave_path() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->slave_name;
}

double B12Emulator::CloseLine() {
  std::lock_guard lock(impl_->mutex);
  impl_->CutLine();
  return impl_->line_cuts.back();
}

void B12Emulator::ReopenLine() {
  std::lock_guard lock(impl_->mutex);
  if (impl_->master_fd < 0) impl_->OpenPty();
}

void B12Emulator::SetFaults(const B12FaultOptions& faults) {
  std::lock_guard lock(impl_->mutex);
  impl_->SetFaults(faults);
}

std::vector<B12HaltEvent> B12Emulator::halts() const {
  std::lock_guard lock(impl_->mutex);
  return {impl_->halts.begin(), impl_->halts.end()};
}

std::vector<double> B12Emulator::line_cuts_s() const {
  std::lock_guard lock(impl_->mutex);
  return {impl_->line_cuts.begin(), impl_->line_cuts.end()};
}

std::chrono::steady_clock::time_point B12Emulator::start_time() const { return impl_->start; }

B12GroundTruth B12Emulator::ground_truth() const {
  std::lock_guard lock(impl_->mutex);
  return {impl_->world.ground_truth_pose(), impl_->world.collision_count(), impl_->path_length_m,
          impl_->world.time_s()};
}

std::vector<B12LogEntry> B12Emulator::log() const {
  std::lock_guard lock(impl_->mutex);
  return {impl_->log.begin(), impl_->log.end()};
}

B12LineCounters B12Emulator::counters() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->counters;
}

std::string B12Emulator::host_bytes() const {
  std::lock_guard lock(impl_->mutex);
  std::string out;
  for (const B12LogEntry& e : impl_->log) {
    if (e.from_host) out += e.bytes;
  }
  return out;
}

std::int64_t B12Emulator::rejected_commands() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->counters.rejected_commands;
}

std::vector<double> B12Emulator::watchdog_firings_s() const {
  std::lock_guard lock(impl_->mutex);
  return {impl_->watchdog_firings.begin(), impl_->watchdog_firings.end()};
}

double B12Emulator::last_watchdog_refresh_s() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->last_watchdog_s;
}

void B12Emulator::WithWorld(const std::function<void(sim::World&)>& fn) {
  std::lock_guard lock(impl_->mutex);
  fn(impl_->world);
}

}  // namespace fbn::robot
