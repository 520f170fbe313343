#include "robot/output_dir.h"

#include <unistd.h>

#include <stdexcept>
#include <system_error>

#include "robot/cli.h"

namespace fbn::robot {
namespace fs = std::filesystem;

OutputDir::OutputDir(fs::path target) : target_(std::move(target)) {
  if (target_.empty()) throw InputError("output folder: the path is empty");
  if (fs::exists(target_) && !fs::is_directory(target_)) {
    throw InputError("output folder " + target_.string() + ": exists and is not a folder");
  }
  const fs::path absolute = fs::absolute(target_).lexically_normal();
  const fs::path parent = absolute.parent_path();
  std::string name = absolute.filename().string();
  name.insert(0, 1, '.');
  name.append(".partial-").append(std::to_string(getpid()));
  staging_ = parent / name;
  std::error_code ec;
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) {
    throw InputError("output folder " + target_.string() + ": cannot create " + staging_.string() +
                     " beside it: " + ec.message());
  }
}

OutputDir::~OutputDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

fs::path OutputDir::File(const fs::path& relative) const {
  const fs::path path = staging_ / relative;
  fs::create_directories(path.parent_path());
  return path;
}

void OutputDir::Commit() {
  if (committed_) return;
  if (!fs::exists(target_)) {
    fs::rename(staging_, target_);
    committed_ = true;
    return;
  }
  for (auto it = fs::recursive_directory_iterator(staging_);
       it != fs::recursive_directory_iterator(); ++it) {
    const fs::path rel = fs::relative(it->path(), staging_);
    const fs::path dst = target_ / rel;
    if (it->is_directory()) {
      fs::create_directories(dst);
    } else {
      fs::create_directories(dst.parent_path());
      fs::rename(it->path(), dst);
    }
  }
  fs::remove_all(staging_);
  committed_ = true;
}

}  // namespace fbn::robot
