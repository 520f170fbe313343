#include "sim/scene.h"

#include <fstream>
#include <sstream>
#include <system_error>

namespace fbn::sim {
namespace {
std::string Join(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += (out.empty() ? "" : "\n") + l;
  return out;
}
}  // namespace

SceneError::SceneError(std::vector<std::string> problems)
    : std::runtime_error(Join(problems)), problems_(std::move(problems)) {}

Scene LoadScene(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw SceneError({name + ": cannot read the scene file: no such file"});
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw SceneError({name + ": cannot read the scene file: not a regular file"});
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in || in.bad()) {
    throw SceneError({name + ": cannot read the scene file: open or read failed"});
  }
  Scene scene = ParseScene(text.str(), name);
  scene.source = path;
  return scene;
}

}  // namespace fbn::sim
