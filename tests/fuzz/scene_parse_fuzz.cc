// libFuzzer target: the scene parser (sim::ParseScene, docs/scene-format.md) fed arbitrary text.
// Its promise, checked for every input: a rejected scene is one SceneError whose every problem
// names the file, a line and a column; an accepted scene loads into the simulator the way
// `fbn run` loads it before the first frame, without an internal error — the Bullet world is
// built and drives a few steps to finite poses, the occupancy grids of the run's resolutions are
// made, the renderer's own checks (sim::CheckRenderable, no OpenGL context needed) pass, the
// camera model and mount exist and the scene's texts go into JSON as the run's metrics and
// report take them. Anything else — another exception, a crash, a sanitizer report —
// aborts, which libFuzzer reports. Run: scripts/fuzz.sh (docs/scene-format.md, "Fuzzing").
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <nlohmann/json.hpp>

#include "nav/calibration.h"
#include "sim/camera_mount.h"
#include "sim/occupancy_grid.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/world.h"

namespace {

/// The file name the parser's messages must carry.
constexpr const char* kSourceName = "fuzz.yaml";
/// The grids fbn run and fbn simulate make of a scene (robot/eval/scene_run.cc): the top-down
/// picture's, and the optimal path's and enclosure support's.
constexpr double kTopDownGridResolution_m = 0.01;
constexpr double kPathGridResolution_m = 0.02;
constexpr double kEnclosureSupport_m = 0.08;
/// A short drive of the world: a translate and a turn at once, for this many physics steps.
constexpr double kProbeTranslate_m = 0.2;
constexpr double kProbeRotate_rad = 0.5;
constexpr int kProbeSteps = 24;

[[noreturn]] void Fail(const std::string& what) {
  std::fprintf(stderr, "scene fuzz: %s\n", what.c_str());
  std::abort();
}

/// Every problem reads "fuzz.yaml:LINE:COLUMN: ..." with LINE and COLUMN positive.
void CheckProblems(const fbn::sim::SceneError& e) {
  if (e.problems().empty()) Fail("a SceneError without problems");
  const std::string prefix = std::string(kSourceName) + ":";
  for (const std::string& p : e.problems()) {
    int line = 0;
    int column = 0;
    if (p.rfind(prefix, 0) != 0 ||
        std::sscanf(p.c_str() + prefix.size(), "%d:%d:", &line, &column) != 2 || line < 1 ||
        column < 1) {
      Fail("a problem without FILE:LINE:COLUMN: " + p);
    }
  }
}

bool Finite(const fbn::sim::Pose2& pose) {
  return std::isfinite(pose.x_m) && std::isfinite(pose.y_m) && std::isfinite(pose.yaw_rad);
}

/// What fbn run builds from the scene before it renders; throws what they throw.
void Load(const fbn::sim::Scene& scene) {
  fbn::sim::World world(scene);
  world.TranslateRelative(kProbeTranslate_m);
  world.RotateRelative(kProbeRotate_rad);
  for (int i = 0; i < kProbeSteps; ++i) world.Step();
  if (!Finite(world.ground_truth_pose()) || !Finite(world.odometry_pose())) {
    Fail("the world drove to a non-finite pose");
  }
  for (const Eigen::Isometry3d& X_WO : world.obstacle_poses_W()) {
    if (!X_WO.matrix().allFinite()) Fail("an obstacle moved to a non-finite pose");
  }
  fbn::sim::MakeOccupancyGrid(scene, kTopDownGridResolution_m);
  fbn::sim::MakeOccupancyGrid(scene, kPathGridResolution_m, scene.robot.radius_m);
  fbn::sim::MakeOccupancyGrid(scene, kPathGridResolution_m, kEnclosureSupport_m);
  fbn::sim::CheckRenderable(scene, {});
  fbn::nav::PinholeCamera::FromModelName(scene.camera.model, scene.camera.width_px,
                                         scene.camera.height_px);
  if (!fbn::sim::CameraInRobot(scene.camera).matrix().allFinite()) Fail("a non-finite X_BC");
  nlohmann::json texts = {
      {"scene", scene.name}, {"description", scene.description}, {"camera", scene.camera.model}};
  for (const fbn::sim::ObstacleSpec& o : scene.obstacles) texts["obstacles"].push_back(o.name);
  texts.dump();  // throws nlohmann::json::type_error for text that is not UTF-8
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  fbn::sim::Scene scene;
  try {
    scene = fbn::sim::ParseScene(text, kSourceName);
  } catch (const fbn::sim::SceneError& e) {
    CheckProblems(e);
    return 0;
  } catch (const std::exception& e) {
    Fail(std::string("the parser threw something other than a SceneError: ") + e.what());
  }
  try {
    Load(scene);
  } catch (const std::exception& e) {
    Fail(std::string("an accepted scene does not load: ") + e.what());
  }
  return 0;
}
