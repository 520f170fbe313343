#include "sim/scene.h"

#include <string>

#include "nav/input_file.h"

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
  std::string text;
  try {
    text = nav::ReadInputFile(path, nav::kMaxTextFileBytes);
  } catch (const nav::InputFileError& e) {
    throw SceneError({name + ": cannot read the scene file: " + e.reason()});
  }
  Scene scene = ParseScene(text, name);
  scene.source = path;
  return scene;
}

CameraMountSpec LoadCameraBlock(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::string text;
  try {
    text = nav::ReadInputFile(path, nav::kMaxTextFileBytes);
  } catch (const nav::InputFileError& e) {
    throw SceneError({name + ": cannot read the camera model file: " + e.reason()});
  }
  return ParseCameraBlock(text, name);
}

}  // namespace fbn::sim
