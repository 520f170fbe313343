#include "robot/output/exit_cleanup.h"

#include <dirent.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <mutex>
#include <stdexcept>
#include <string>

namespace fbn::robot {
namespace {

/// Paths one process can have registered at once (each output takes up to about 8: its
/// staging, its lock and the folders created to hold it).
constexpr int kSlotCount = 64;
constexpr std::size_t kMaxPathBytes = 4096;
/// Deepest folder the async-signal-safe removal descends into (staging trees are a few deep);
/// each level takes kDirentBufferBytes of stack.
constexpr int kMaxRemoveDepth = 32;
constexpr std::size_t kDirentBufferBytes = 1024;
/// Passes over one folder before its removal gives up (entries made while it is emptied).
constexpr int kMaxEmptyPasses = 8;
/// The reaper retries a tree that a dying writer was still filling, and a lock the dead process
/// has not yet released, this often and this far apart (2 s in all).
constexpr int kReaperRetries = 40;
constexpr long kReaperRetryInterval_ns = 50'000'000;

/// Signals after which the process cleans up and ends.
constexpr int kCleanupSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};

enum SlotState : int { kFree = 0, kFilling = 1, kActive = 2 };

struct Slot {
  std::atomic<int> state;
  std::atomic<unsigned long> order;  ///< registration sequence: cleaned newest first
  int kind;
  char path[kMaxPathBytes];
};

struct Table {
  std::atomic<unsigned long> next_order;
  Slot slots[kSlotCount];
};

static_assert(std::atomic<int>::is_always_lock_free);
static_assert(std::atomic<unsigned long>::is_always_lock_free);

/// The table, in memory shared with the reaper; null until the first registration, and in a
/// forked child (which has its own outputs, its own table and its own reaper).
std::atomic<Table*> g_table{nullptr};
/// The write end of the reaper's pipe; -1 until the reaper starts, and in a forked child.
std::atomic<int> g_reaper_write_fd{-1};
std::mutex g_setup_mutex;  ///< guards creating the table and starting the reaper

bool IsDotOrDotDot(const char* name) {
  return name[0] == '.' && (name[1] == '\0' || (name[1] == '.' && name[2] == '\0'));
}

bool RemoveAt(int dir_fd, const char* name, int depth);

/// Removes every entry of the open folder `fd`. Entries may be added while it works (a writer
/// still running), so it passes over the folder until a pass finds it empty.
bool EmptyFolder(int fd, int depth) {
  alignas(alignof(dirent64)) char buffer[kDirentBufferBytes];
  for (int pass = 0; pass < kMaxEmptyPasses; ++pass) {
    if (lseek(fd, 0, SEEK_SET) < 0) return false;
    bool found = false;
    bool ok = true;
    for (;;) {
      const ssize_t n = getdents64(fd, buffer, sizeof buffer);
      if (n < 0) return false;
      if (n == 0) break;
      for (ssize_t at = 0; at < n;) {
        const auto* entry = reinterpret_cast<const dirent64*>(buffer + at);
        at += entry->d_reclen;
        if (IsDotOrDotDot(entry->d_name)) continue;
        found = true;
        if (!RemoveAt(fd, entry->d_name, depth + 1)) ok = false;
      }
    }
    if (!found) return true;
    if (!ok) return false;
  }
  return false;
}

/// Removes `name` in the folder `dir_fd`: a file or link by unlinkat, a folder by emptying it
/// first (never following a symbolic link).
bool RemoveAt(int dir_fd, const char* name, int depth) {
  if (unlinkat(dir_fd, name, 0) == 0 || errno == ENOENT) return true;
  if (errno != EISDIR && errno != EPERM) return false;
  if (depth >= kMaxRemoveDepth) return false;
  const int fd = openat(dir_fd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return errno == ENOENT;
  const bool emptied = EmptyFolder(fd, depth);
  close(fd);
  return emptied && (unlinkat(dir_fd, name, AT_REMOVEDIR) == 0 || errno == ENOENT);
}

void Pause() {
  timespec interval{0, kReaperRetryInterval_ns};
  while (nanosleep(&interval, &interval) != 0 && errno == EINTR) {
  }
}

/// Unlinks a lock file. From the signal handler the process itself holds the lock. From the
/// reaper the lock is stale only once nobody holds it and it is still the file at `path` (another
/// run may have taken the name since); the dead process's lock may be released a moment after
/// the reaper wakes (the kernel closes a dying process's files in no set order), so it retries.
void ReleaseLockFile(const char* path, bool from_reaper) {
  if (!from_reaper) {
    unlink(path);
    return;
  }
  const int fd = open(path, O_RDWR | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return;
  bool locked = flock(fd, LOCK_EX | LOCK_NB) == 0;
  for (int attempt = 0; !locked && attempt < kReaperRetries; ++attempt) {
    Pause();
    locked = flock(fd, LOCK_EX | LOCK_NB) == 0;
  }
  struct stat held {};
  struct stat named {};
  if (locked && fstat(fd, &held) == 0 && stat(path, &named) == 0 && held.st_dev == named.st_dev &&
      held.st_ino == named.st_ino) {
    unlink(path);
  }
  close(fd);
}

void CleanSlot(const Slot& slot, bool from_reaper) {
  switch (static_cast<CleanupKind>(slot.kind)) {
    case CleanupKind::kRemoveTree:
      for (int attempt = 0; !RemoveTreeNow(slot.path) && from_reaper && attempt < kReaperRetries;
           ++attempt) {
        Pause();
      }
      break;
    case CleanupKind::kReleaseLock:
      ReleaseLockFile(slot.path, from_reaper);
      break;
    case CleanupKind::kRemoveIfEmpty:
      rmdir(slot.path);
      break;
  }
}

/// Cleans every active slot, newest registration first. System calls only.
void CleanEverything(Table* table, bool from_reaper) {
  if (table == nullptr) return;
  unsigned long below = ~0UL;
  for (;;) {
    int newest = -1;
    unsigned long newest_order = 0;
    for (int i = 0; i < kSlotCount; ++i) {
      const Slot& s = table->slots[i];
      const unsigned long order = s.order.load();
      if (s.state.load() == kActive && order < below && (newest < 0 || order > newest_order)) {
        newest = i;
        newest_order = order;
      }
    }
    if (newest < 0) return;
    CleanSlot(table->slots[newest], from_reaper);
    below = newest_order;
  }
}

extern "C" void OnCleanupSignal(int signal_number) {
  const int saved_errno = errno;
  CleanEverything(g_table.load(), /*from_reaper=*/false);
  errno = saved_errno;
  // SA_RESETHAND restored the default action; the signal is blocked while this handler runs, so
  // it is delivered, and ends the process, as the handler returns.
  raise(signal_number);
}

/// Writes the decimal digits of `value` into `out` (no library calls); returns the end.
char* AppendNumber(char* out, long value) {
  char digits[24];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + value % 10);
    value /= 10;
  } while (value > 0);
  while (n > 0) *out++ = digits[--n];
  return out;
}

/// Names the reaper "fbn-reaper (for pid N)" in ps and top instead of the command it was forked
/// from: the command line is the memory argv[0] points into, which it overwrites in place.
void NameReaper(pid_t watched) {
  prctl(PR_SET_NAME, "fbn-reaper", 0, 0, 0);
  const int fd = open("/proc/self/cmdline", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  char probe[4096];
  std::size_t length = 0;
  for (ssize_t n; (n = read(fd, probe, sizeof probe)) > 0;) length += static_cast<std::size_t>(n);
  close(fd);
  char title[64] = "fbn-reaper (for pid ";
  char* end = AppendNumber(title + std::strlen(title), watched);
  *end++ = ')';
  const std::size_t title_length = static_cast<std::size_t>(end - title);
  if (length <= title_length) return;
  std::memset(program_invocation_name, 0, length);
  std::memcpy(program_invocation_name, title, title_length);
}

/// The reaper: waits for the end of the pipe's write side (held only by the process it watches),
/// then cleans what that process left registered.
[[noreturn]] void ReaperMain(int read_fd, Table* table, pid_t watched) {
  setsid();  // out of the terminal's process group: a Ctrl-C or a group kill does not reach it
  NameReaper(watched);
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  for (const int s : kCleanupSignals) sigaction(s, &default_action, nullptr);
  if (read_fd != STDIN_FILENO) {
    dup2(read_fd, STDIN_FILENO);
  }
  const int null_fd = open("/dev/null", O_RDWR | O_CLOEXEC);
  if (null_fd >= 0) {
    dup2(null_fd, STDOUT_FILENO);
    dup2(null_fd, STDERR_FILENO);
  }
  close_range(3, ~0U, 0);  // nothing of the watched process's stays open here
  char byte = 0;
  for (;;) {
    const ssize_t n = read(STDIN_FILENO, &byte, 1);
    if (n == 0) break;
    if (n < 0 && errno != EINTR) break;
  }
  CleanEverything(table, /*from_reaper=*/true);
  _exit(0);
}

/// Starts the reaper as a grandchild (so it is nobody's child to wait for) and keeps the pipe's
/// write end open for the rest of this process's life.
void StartReaper(Table* table) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("cleanup reaper: pipe: ") + std::strerror(errno));
  }
  const pid_t watched = getpid();
  const pid_t child = fork();
  if (child < 0) {
    throw std::runtime_error(std::string("cleanup reaper: fork: ") + std::strerror(errno));
  }
  if (child == 0) {
    close(fds[1]);
    const pid_t grandchild = fork();
    if (grandchild != 0) _exit(grandchild < 0 ? 1 : 0);
    ReaperMain(fds[0], table, watched);
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    close(fds[1]);
    throw std::runtime_error("cleanup reaper: cannot start it");
  }
  // fds[1] stays open until this process ends: its closing is what wakes the reaper.
  g_reaper_write_fd.store(fds[1]);
}

/// In a forked child: the parent's table and reaper are the parent's.
void ForgetParentsCleanup() {
  g_table.store(nullptr);
  const int fd = g_reaper_write_fd.exchange(-1);
  if (fd >= 0) close(fd);
}

Table& SharedTable() {
  std::lock_guard<std::mutex> lock(g_setup_mutex);
  if (Table* table = g_table.load()) return *table;
  void* memory =
      mmap(nullptr, sizeof(Table), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (memory == MAP_FAILED) {
    throw std::runtime_error(std::string("cleanup table: mmap: ") + std::strerror(errno));
  }
  auto* table = new (memory) Table{};  // zero-filled by mmap: every slot kFree
  static const bool registered = pthread_atfork(nullptr, nullptr, ForgetParentsCleanup) == 0;
  if (!registered) throw std::runtime_error("cleanup table: pthread_atfork failed");
  StartReaper(table);
  g_table.store(table);
  return *table;
}

}  // namespace

bool RemoveTreeNow(const char* path) { return RemoveAt(AT_FDCWD, path, 0); }

void InstallSignalCleanup() {
  struct sigaction action {};
  action.sa_handler = OnCleanupSignal;
  action.sa_flags = SA_RESETHAND;
  sigemptyset(&action.sa_mask);
  for (const int s : kCleanupSignals) sigaddset(&action.sa_mask, s);
  for (const int s : kCleanupSignals) sigaction(s, &action, nullptr);
}

CleanupRegistration::CleanupRegistration(const std::filesystem::path& absolute_path,
                                         CleanupKind kind) {
  const std::string& text = absolute_path.native();
  if (!absolute_path.is_absolute() || text.size() >= kMaxPathBytes) {
    throw std::runtime_error("cleanup: cannot register " + text +
                             " (not absolute, or longer than the table holds)");
  }
  Table& table = SharedTable();
  for (int i = 0; i < kSlotCount; ++i) {
    int expected = kFree;
    if (!table.slots[i].state.compare_exchange_strong(expected, kFilling)) continue;
    Slot& slot = table.slots[i];
    slot.kind = static_cast<int>(kind);
    std::memcpy(slot.path, text.c_str(), text.size() + 1);
    slot.order.store(table.next_order.fetch_add(1) + 1);
    slot.state.store(kActive);
    table_ = &table;
    slot_ = i;
    owner_pid_ = getpid();
    return;
  }
  throw std::runtime_error("cleanup: more than " + std::to_string(kSlotCount) +
                           " paths registered at once");
}

CleanupRegistration::~CleanupRegistration() { Release(); }

CleanupRegistration::CleanupRegistration(CleanupRegistration&& other) noexcept
    : table_(other.table_), slot_(other.slot_), owner_pid_(other.owner_pid_) {
  other.slot_ = -1;
}

CleanupRegistration& CleanupRegistration::operator=(CleanupRegistration&& other) noexcept {
  if (this != &other) {
    Release();
    table_ = other.table_;
    slot_ = other.slot_;
    owner_pid_ = other.owner_pid_;
    other.slot_ = -1;
  }
  return *this;
}

void CleanupRegistration::Release() {
  if (slot_ < 0) return;
  if (owner_pid_ == getpid()) static_cast<Table*>(table_)->slots[slot_].state.store(kFree);
  slot_ = -1;
}

}  // namespace fbn::robot
