#include "robot/output/output_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <system_error>

#include "robot/common/input_error.h"

namespace fbn::robot {
namespace fs = std::filesystem;

namespace {

/// Attempts to take a lock whose file another process swaps (unlinks and recreates) meanwhile.
constexpr int kMaxLockAttempts = 100;
/// What the marker file says to a person who finds it.
constexpr std::string_view kMarkerText =
    "This folder was written by fbn. The next fbn command writing here replaces it whole.\n";
/// Names used inside an in-place output folder.
constexpr std::string_view kInPlaceLock = ".fbn-lock";
constexpr std::string_view kInPlaceStagingPrefix = ".fbn-partial-";
constexpr std::string_view kInPlaceTrashPrefix = ".fbn-trash-";

std::string ErrnoText() { return std::strerror(errno); }
std::string Pid() { return std::to_string(getpid()); }

bool StartsWith(std::string_view text, std::string_view prefix) {
  return text.substr(0, prefix.size()) == prefix;
}

/// `.NAME` + suffix, the hidden siblings of an output beside it.
fs::path Sibling(const fs::path& absolute, std::string_view suffix) {
  return absolute.parent_path() / ("." + absolute.filename().string() + std::string(suffix));
}

void CheckRelative(const fs::path& relative) {
  bool bad = relative.empty() || relative.is_absolute();
  for (const fs::path& part : relative) bad = bad || part == "..";
  if (bad) throw std::invalid_argument("output: bad relative path '" + relative.string() + "'");
}

/// Writes `bytes` to a new file at `path`, checking every write, the fsync and the close.
/// Messages name `shown` (the path as the result will have it).
void WriteCheckedFile(const fs::path& path, std::string_view bytes, const fs::path& shown) {
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw OutputError(shown.string() + ": cannot create: " + ErrnoText());
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string reason = n < 0 ? ErrnoText() : "no progress";
      close(fd);
      throw OutputError(shown.string() + ": cannot write: " + reason);
    }
    done += static_cast<std::size_t>(n);
  }
  if (fsync(fd) != 0) {
    const std::string reason = ErrnoText();
    close(fd);
    throw OutputError(shown.string() + ": cannot write (fsync): " + reason);
  }
  if (close(fd) != 0) throw OutputError(shown.string() + ": cannot write (close): " + ErrnoText());
}

void FsyncPath(const fs::path& path, int flags, const fs::path& shown) {
  const int fd = open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw OutputError(shown.string() + ": cannot open to sync: " + ErrnoText());
  const bool ok = fsync(fd) == 0;
  const std::string reason = ok ? "" : ErrnoText();
  close(fd);
  if (!ok) throw OutputError(shown.string() + ": cannot write (fsync): " + reason);
}

/// fsyncs every file and folder of the tree (files written by child processes included).
void SyncTree(const fs::path& root, const fs::path& shown_root) {
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    const fs::path shown = shown_root / fs::relative(it->path(), root);
    if (it->is_symlink()) continue;
    FsyncPath(it->path(), it->is_directory() ? O_RDONLY | O_DIRECTORY : O_RDONLY, shown);
  }
  FsyncPath(root, O_RDONLY | O_DIRECTORY, shown_root);
}

/// Creates the folders of `relative` below `root`, never `root` itself: once a signal handler
/// has removed the staging root, nothing can bring it back.
void MakeFoldersBelow(const fs::path& root, const fs::path& relative, const fs::path& shown) {
  fs::path at = root;
  for (const fs::path& part : relative) {
    at /= part;
    if (mkdir(at.c_str(), 0755) == 0 || errno == EEXIST) continue;
    throw OutputError(shown.string() + ": cannot create folder " +
                      (shown / fs::relative(at, root)).string() + ": " + ErrnoText());
  }
}

/// Whether `path` is the root of a mount (it cannot be renamed; staging beside it would be on
/// another file system).
bool IsMountPoint(const fs::path& path) {
  struct statx info {};
  if (statx(AT_FDCWD, path.c_str(), 0, STATX_BASIC_STATS, &info) == 0 &&
      (info.stx_attributes_mask & STATX_ATTR_MOUNT_ROOT) != 0) {
    return (info.stx_attributes & STATX_ATTR_MOUNT_ROOT) != 0;
  }
  struct stat self {};
  struct stat parent {};
  return stat(path.c_str(), &self) == 0 && stat(path.parent_path().c_str(), &parent) == 0 &&
         self.st_dev != parent.st_dev;
}

/// Whether the working folder is `folder` or below it (renaming it away would strand the shell).
bool HoldsWorkingFolder(const fs::path& folder) {
  std::error_code ec;
  const fs::path cwd = fs::current_path(ec);
  if (ec) return false;
  auto c = cwd.begin();
  for (auto f = folder.begin(); f != folder.end(); ++f, ++c) {
    if (c == cwd.end() || *c != *f) return false;
  }
  return true;
}

void FsyncFolder(const fs::path& folder) { FsyncPath(folder, O_RDONLY | O_DIRECTORY, folder); }

void RenameOrThrow(const fs::path& from, const fs::path& to, const fs::path& shown) {
  if (rename(from.c_str(), to.c_str()) != 0) {
    throw OutputError(shown.string() + ": cannot put the result in place (rename " + from.string() +
                      " -> " + to.string() + "): " + ErrnoText());
  }
}

/// Removes the entries of `folder` whose names start with one of `prefixes` (stale staging of
/// runs that died; only called under the output's lock, so no live run owns them).
void RemoveStale(const fs::path& folder, std::initializer_list<std::string> prefixes) {
  std::error_code ec;
  for (auto it = fs::directory_iterator(folder, ec); !ec && it != fs::directory_iterator();
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    for (const std::string& prefix : prefixes) {
      if (StartsWith(name, prefix)) RemoveTreeNow(it->path().c_str());
    }
  }
}

}  // namespace

namespace output_detail {

Claim::Claim(const fs::path& target, std::string what, bool folder)
    : what_(std::move(what)), shown_(target) {
  ResolveTarget(target, folder);
  in_place_ = folder && existed_ &&
              (IsMountPoint(absolute_) || HoldsWorkingFolder(absolute_) ||
               access(absolute_.parent_path().c_str(), W_OK) != 0);
  try {
    CreateParents();
    TakeLock(in_place_ ? absolute_ / kInPlaceLock : Sibling(absolute_, ".lock"));
  } catch (...) {
    RemoveCreatedParents();  // no destructor runs for a constructor that throws
    throw;
  }
}

Claim::~Claim() {
  ReleaseLock();
  RemoveCreatedParents();
}

void Claim::RemoveCreatedParents() {
  for (auto it = created_parents_.rbegin(); it != created_parents_.rend(); ++it) {
    rmdir(it->c_str());
  }
  created_parents_.clear();
}

void Claim::ResolveTarget(const fs::path& target, bool folder) {
  const std::string named = what_ + " " + target.string();
  if (target.empty()) throw InputError(what_ + ": the path is empty");
  absolute_ = fs::absolute(target).lexically_normal();
  if (absolute_.filename().empty()) absolute_ = absolute_.parent_path();  // "out/" is "out"
  if (absolute_ == absolute_.root_path()) throw InputError(named + ": cannot write to the root");
  std::error_code ec;
  if (fs::is_symlink(fs::symlink_status(absolute_, ec))) {
    if (!fs::exists(fs::status(absolute_, ec))) {
      throw InputError(named + ": is a symbolic link to " +
                       fs::read_symlink(absolute_, ec).string() + ", which does not exist");
    }
    absolute_ = fs::canonical(absolute_, ec);
  }
  const fs::file_status status = fs::status(absolute_, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) {
    throw InputError(named + ": " + ec.message());
  }
  existed_ = fs::exists(status);
  if (!existed_) return;
  if (folder && !fs::is_directory(status)) throw InputError(named + ": exists and is not a folder");
  if (!folder && fs::is_directory(status)) {
    throw InputError(named + ": is a folder; expected a file name");
  }
  if (!folder && !fs::is_regular_file(status)) {
    throw InputError(named + ": exists and is not a regular file (a device, a FIFO or a socket)");
  }
}

void Claim::CreateParents() {
  const std::string named = what_ + " " + shown_.string();
  std::vector<fs::path> missing;
  std::error_code ec;
  for (fs::path p = absolute_.parent_path(); !fs::exists(fs::symlink_status(p, ec));
       p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.root_path()) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    parent_registrations_.emplace_back(*it, CleanupKind::kRemoveIfEmpty);
    if (mkdir(it->c_str(), 0755) == 0) {
      created_parents_.push_back(*it);
    } else if (errno == EEXIST) {  // another process made it meanwhile: it is theirs
      parent_registrations_.pop_back();
    } else {
      throw InputError(named + ": cannot create folder " + it->string() + ": " + ErrnoText());
    }
  }
  const fs::path parent = absolute_.parent_path();
  if (!fs::is_directory(parent, ec)) {
    throw InputError(named + ": " + parent.string() + " is not a folder");
  }
}

void Claim::TakeLock(const fs::path& lock_path) {
  const std::string named = what_ + " " + shown_.string();
  for (int attempt = 0; attempt < kMaxLockAttempts; ++attempt) {
    const int fd = open(lock_path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0) {
      throw InputError(named + ": cannot create its lock file " + lock_path.string() + ": " +
                       ErrnoText());
    }
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const bool held = errno == EWOULDBLOCK;
      const std::string reason = ErrnoText();
      char pid[32] = {};
      const ssize_t n = pread(fd, pid, sizeof pid - 1, 0);
      close(fd);
      if (held) {
        throw InputError(named + ": another fbn process (pid " +
                         (n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : "unknown") +
                         ") is writing it; wait for it to finish or choose another path");
      }
      throw InputError(named + ": cannot lock " + lock_path.string() + ": " + reason);
    }
    struct stat held {};
    struct stat named_file {};
    if (fstat(fd, &held) == 0 && stat(lock_path.c_str(), &named_file) == 0 &&
        held.st_dev == named_file.st_dev && held.st_ino == named_file.st_ino) {
      lock_fd_ = fd;
      lock_path_ = lock_path;
      lock_registration_ = CleanupRegistration(lock_path_, CleanupKind::kReleaseLock);
      const std::string pid = Pid();
      if (ftruncate(fd, 0) != 0 || pwrite(fd, pid.data(), pid.size(), 0) < 0) {
        // The pid is only for the message of a refused second run; the lock holds without it.
      }
      return;
    }
    close(fd);  // the file was unlinked by its previous holder: take the new one
  }
  throw InputError(named + ": cannot take its lock " + lock_path.string());
}

void Claim::KeepParents() {
  created_parents_.clear();
  parent_registrations_.clear();
}

void Claim::ReleaseLock() {
  if (lock_fd_ < 0) return;
  unlink(lock_path_.c_str());  // while still held: a waiting process then retries a new file
  close(lock_fd_);
  lock_fd_ = -1;
  lock_registration_.Release();
}

}  // namespace output_detail

OutputDir::OutputDir(fs::path target)
    : target_(std::move(target)), claim_(target_, "output folder", true) {
  const fs::path& absolute = claim_.absolute();
  if (claim_.existed()) {
    bool marked = false;
    std::string foreign;
    std::error_code ec;
    for (auto it = fs::directory_iterator(absolute, ec); !ec && it != fs::directory_iterator();
         it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (name == kOutputMarker) marked = true;
      const bool ours =
          claim_.in_place() && (name == kInPlaceLock || StartsWith(name, kInPlaceStagingPrefix) ||
                                StartsWith(name, kInPlaceTrashPrefix));
      if (!ours && foreign.empty()) foreign = name;
    }
    if (ec) throw InputError("output folder " + target_.string() + ": " + ec.message());
    if (!marked && !foreign.empty()) {
      throw InputError("output folder " + target_.string() + ": holds files fbn did not write ('" +
                       foreign +
                       "'); fbn replaces an output folder whole, so it writes only into an "
                       "empty folder or an earlier fbn result: empty it or choose another");
    }
  }
  if (claim_.in_place()) {
    RemoveStale(absolute, {std::string(kInPlaceStagingPrefix), std::string(kInPlaceTrashPrefix)});
    staging_ = absolute / (std::string(kInPlaceStagingPrefix) + Pid());
  } else {
    const std::string name = "." + absolute.filename().string();
    RemoveStale(absolute.parent_path(), {name + ".partial-", name + ".trash-"});
    staging_ = Sibling(absolute, ".partial-" + Pid());
  }
  staging_registration_ = CleanupRegistration(staging_, CleanupKind::kRemoveTree);
  if (mkdir(staging_.c_str(), 0755) != 0) {
    throw InputError("output folder " + target_.string() + ": cannot create " + staging_.string() +
                     (claim_.in_place() ? " in it: " : " beside it: ") + ErrnoText());
  }
}

OutputDir::~OutputDir() {
  if (!committed_) RemoveTreeNow(staging_.c_str());
}

fs::path OutputDir::File(const fs::path& relative) const {
  CheckRelative(relative);
  MakeFoldersBelow(staging_, relative.parent_path(), target_);
  return staging_ / relative;
}

void OutputDir::Write(const fs::path& relative, std::string_view bytes) const {
  WriteCheckedFile(File(relative), bytes, target_ / relative);
}

void OutputDir::Commit() {
  if (committed_) return;
  Write(fs::path(kOutputMarker), kMarkerText);
  SyncTree(staging_, target_);
  if (claim_.in_place()) {
    CommitInPlace();
  } else {
    CommitByRename();
  }
  committed_ = true;
  claim_.KeepParents();
  claim_.ReleaseLock();
}

void OutputDir::CommitByRename() {
  const fs::path& absolute = claim_.absolute();
  struct stat existing {};
  if (lstat(absolute.c_str(), &existing) != 0) {
    RenameOrThrow(staging_, absolute, target_);
    staging_registration_.Release();
  } else if (renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, absolute.c_str(), RENAME_EXCHANGE) ==
             0) {
    // The staging path now holds the previous result.
    if (RemoveTreeNow(staging_.c_str())) staging_registration_.Release();
  } else if (errno == EINVAL || errno == ENOSYS || errno == EOPNOTSUPP) {
    // A file system without an atomic exchange: the previous result goes aside first.
    const fs::path trash = Sibling(absolute, ".trash-" + Pid());
    CleanupRegistration trash_registration(trash, CleanupKind::kRemoveTree);
    RenameOrThrow(absolute, trash, target_);
    if (rename(staging_.c_str(), absolute.c_str()) != 0) {
      const std::string reason = ErrnoText();
      rename(trash.c_str(), absolute.c_str());
      throw OutputError(target_.string() + ": cannot put the result in place: " + reason);
    }
    staging_registration_.Release();
    RemoveTreeNow(trash.c_str());
  } else {
    throw OutputError(target_.string() + ": cannot put the result in place: " + ErrnoText());
  }
  FsyncFolder(absolute.parent_path());
}

void OutputDir::CommitInPlace() {
  const fs::path& absolute = claim_.absolute();
  const fs::path trash = absolute / (std::string(kInPlaceTrashPrefix) + Pid());
  CleanupRegistration trash_registration(trash, CleanupKind::kRemoveTree);
  if (mkdir(trash.c_str(), 0755) != 0) {
    throw OutputError(target_.string() + ": cannot create " + trash.string() + ": " + ErrnoText());
  }
  for (const fs::directory_entry& entry : fs::directory_iterator(absolute)) {
    const fs::path name = entry.path().filename();
    if (name == staging_.filename() || name == trash.filename() || name == kInPlaceLock) continue;
    RenameOrThrow(entry.path(), trash / name, target_);
  }
  // The marker first: a commit cut short still leaves a folder the next fbn may replace.
  RenameOrThrow(staging_ / kOutputMarker, absolute / kOutputMarker, target_);
  for (const fs::directory_entry& entry : fs::directory_iterator(staging_)) {
    RenameOrThrow(entry.path(), absolute / entry.path().filename(), target_);
  }
  rmdir(staging_.c_str());
  staging_registration_.Release();
  RemoveTreeNow(trash.c_str());
  FsyncFolder(absolute);
}

OutputFile::OutputFile(fs::path target)
    : target_(std::move(target)), claim_(target_, "output file", false) {
  const fs::path& absolute = claim_.absolute();
  RemoveStale(absolute.parent_path(), {"." + absolute.filename().string() + ".partial-"});
  staging_ = Sibling(absolute, ".partial-" + Pid());
  staging_registration_ = CleanupRegistration(staging_, CleanupKind::kRemoveTree);
}

OutputFile::~OutputFile() {
  if (!committed_) unlink(staging_.c_str());
}

void OutputFile::Commit(std::string_view bytes) {
  if (committed_) return;
  WriteCheckedFile(staging_, bytes, target_);
  RenameOrThrow(staging_, claim_.absolute(), target_);
  staging_registration_.Release();
  committed_ = true;
  FsyncFolder(claim_.absolute().parent_path());
  claim_.KeepParents();
  claim_.ReleaseLock();
}

}  // namespace fbn::robot
