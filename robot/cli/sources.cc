#include "robot/cli/sources.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <utility>

#include "robot/b12/b12_config.h"
#include "robot/b12/b12_driver.h"
#include "robot/cli/cli.h"
#include "robot/cli/remote_sources.h"
#include "robot/video/video_camera.h"
#include "sim/camera_mount.h"

namespace fbn::robot {
namespace {

constexpr const char* kCameraForms =
    "sim:SCENE, video:FILE, v4l2:/dev/videoN or remote:tcp://HOST:PORT";
constexpr const char* kRobotForms = "sim:SCENE, b12:DEVICE or remote:tcp://HOST:PORT";

std::string Quoted(const std::string& text) { return "\"" + text + "\""; }

// Why `path` cannot be opened as a `kind` ("no such file", "not a character device"), or "".
std::string PathProblem(const std::string& path, bool want_device) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    return errno == ENOENT ? (want_device ? "no such device" : "no such file")
                           : std::strerror(errno);
  }
  if (want_device && !S_ISCHR(st.st_mode)) return "not a character device";
  if (!want_device && !S_ISREG(st.st_mode)) return "not a regular file";
  return "";
}

Source::Scheme SchemeOf(const std::string& name, const std::string& option, SourceRole role,
                        const std::string& text) {
  const bool camera = role == SourceRole::kCamera;
  if (name == "sim") return Source::Scheme::kSim;
  if (name == "remote") return Source::Scheme::kRemote;
  if (camera && name == "video") return Source::Scheme::kVideo;
  if (camera && name == "v4l2") return Source::Scheme::kV4l2;
  if (!camera && name == "b12") return Source::Scheme::kB12;
  throw InputError(option + " " + Quoted(text) + ": unknown source; expected " +
                   (camera ? kCameraForms : kRobotForms));
}

// A v4l2: target may be an index N for /dev/videoN.
std::string DevicePath(const Source& source) {
  if (source.scheme == Source::Scheme::kV4l2 && !source.target.empty() &&
      source.target.find_first_not_of("0123456789") == std::string::npos) {
    return "/dev/video" + source.target;
  }
  return source.target;
}

}  // namespace

Source ParseSource(const std::string& text, const std::string& option, SourceRole role) {
  const std::string::size_type colon = text.find(':');
  if (colon == std::string::npos) {
    throw InputError(option + " " + Quoted(text) + ": expected " +
                     (role == SourceRole::kCamera ? kCameraForms : kRobotForms));
  }
  Source source;
  source.text = text;
  source.scheme = SchemeOf(text.substr(0, colon), option, role, text);
  source.target = text.substr(colon + 1);
  if (source.target.empty()) {
    throw InputError(option + " " + Quoted(text) + ": nothing after \"" + text.substr(0, colon) +
                     ":\"");
  }
  std::string problem;
  switch (source.scheme) {
    case Source::Scheme::kSim:
    case Source::Scheme::kVideo:
      problem = PathProblem(source.target, false);
      break;
    case Source::Scheme::kV4l2:
    case Source::Scheme::kB12:
      problem = PathProblem(DevicePath(source), true);
      break;
    case Source::Scheme::kRemote:
      problem = remote::EndpointProblem(source.target);
      break;
  }
  if (!problem.empty()) throw InputError(option + " " + Quoted(text) + ": " + problem);
  return source;
}

Eigen::Vector2d ParseGoal(const std::string& text, const std::string& option) {
  const std::string::size_type comma = text.find(',');
  auto number = [&](const std::string& part, double* value) {
    std::size_t used = 0;
    try {
      *value = std::stod(part, &used);
    } catch (const std::exception&) {
      return false;
    }
    return used == part.size() && std::isfinite(*value);
  };
  double x = 0.0, y = 0.0;
  if (comma == std::string::npos || !number(text.substr(0, comma), &x) ||
      !number(text.substr(comma + 1), &y)) {
    throw InputError(option + " " + Quoted(text) +
                     ": expected X,Y, two finite numbers in metres (e.g. 5,0)");
  }
  return {x, y};
}

struct Backends::Impl {
  std::unique_ptr<SimBackend> sim;
  sim::Scene scene;
  sim::CameraMountSpec mount;
  double robot_radius_m = 0.17;
  std::unique_ptr<Camera> own_camera;
  std::unique_ptr<Robot> own_robot;
  Camera* camera = nullptr;
  Robot* robot = nullptr;
  HalStatus camera_status, robot_status;

  void BuildSim(const Source& source) {
    scene = sim::LoadScene(source.target);
    sim = std::make_unique<SimBackend>(scene);
    mount = scene.camera;
    robot_radius_m = scene.robot.radius_m;
  }

  void BuildRobot(const Source& source, const BackendOptions& options) {
    switch (source.scheme) {
      case Source::Scheme::kSim:
        if (!sim) BuildSim(source);
        robot = &sim->robot();
        return;
      case Source::Scheme::kB12: {
        B12RobotOptions b12;
        if (!options.b12_config_file.empty()) {
          try {
            b12.config = LoadB12Config(options.b12_config_file);
          } catch (const B12ConfigError& e) {
            throw InputError(e.what());
          }
        }
        auto driver = std::make_unique<B12Robot>(source.target, b12);
        if (!driver->health().connected) {
          robot_status = {HalError::kDisconnected,
                          source.text + ": B12 not reachable: " + driver->health().detail};
        }
        own_robot = std::move(driver);
        break;
      }
      case Source::Scheme::kRemote: {
        auto remote_robot = remote::ConnectRobot(source.target);
        robot_status = remote_robot.status;
        own_robot = std::move(remote_robot.robot);
        break;
      }
      default:
        throw std::logic_error("robot source scheme");
    }
    robot = own_robot.get();
  }

  void BuildCamera(const Source& source) {
    switch (source.scheme) {
      case Source::Scheme::kSim:
        camera = &sim->camera();
        return;
      case Source::Scheme::kVideo:
      case Source::Scheme::kV4l2: {
        VideoCameraOptions video;
        video.model = sim::CameraModel(mount);
        VideoSource device{source.scheme == Source::Scheme::kVideo ? VideoSource::Kind::kFile
                                                                   : VideoSource::Kind::kV4l2,
                           DevicePath(source)};
        auto video_camera = std::make_unique<VideoCamera>(device, video);
        camera_status = video_camera->status();
        own_camera = std::move(video_camera);
        break;
      }
      case Source::Scheme::kRemote: {
        auto remote_camera = remote::ConnectCamera(source.target);
        camera_status = remote_camera.status;
        own_camera = std::move(remote_camera.camera);
        break;
      }
      default:
        throw std::logic_error("camera source scheme");
    }
    camera = own_camera.get();
  }
};

Backends::Backends(const std::optional<Source>& camera, const std::optional<Source>& robot,
                   const BackendOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.robot_radius_m = options.robot_radius_m;
  const bool sim_camera = camera && camera->scheme == Source::Scheme::kSim;
  if (sim_camera && options.camera_model_file) {
    throw InputError(
        "--camera-model: a sim: camera renders with its scene's camera block; give "
        "--camera-model only for video:, v4l2: or remote: cameras");
  }
  if (sim_camera && robot &&
      (robot->scheme != Source::Scheme::kSim ||
       std::filesystem::weakly_canonical(robot->target) !=
           std::filesystem::weakly_canonical(camera->target))) {
    throw InputError("--camera " + Quoted(camera->text) +
                     ": a simulated camera rides on the simulated robot of the same scene; give "
                     "--robot sim:" +
                     camera->target);
  }
  if (options.camera_model_file) {
    try {
      m.mount = sim::LoadCameraBlock(*options.camera_model_file);
    } catch (const sim::SceneError& e) {
      throw InputError(std::string("--camera-model: ") + e.what());
    }
  }
  if (sim_camera) m.BuildSim(*camera);
  if (robot) m.BuildRobot(*robot, options);
  // A robot that does not answer ends the command: the camera is not opened (nor waited for).
  if (camera && m.robot_status.ok()) m.BuildCamera(*camera);
}

Backends::~Backends() = default;

Camera& Backends::camera() {
  if (impl_->camera == nullptr) throw std::logic_error("Backends: no camera source");
  return *impl_->camera;
}
Robot& Backends::robot() {
  if (impl_->robot == nullptr) throw std::logic_error("Backends: no robot source");
  return *impl_->robot;
}
HalStatus Backends::camera_status() const { return impl_->camera_status; }
HalStatus Backends::robot_status() const { return impl_->robot_status; }
SimBackend* Backends::sim() { return impl_->sim.get(); }
const sim::Scene& Backends::scene() const { return impl_->scene; }
const sim::CameraMountSpec& Backends::camera_mount() const { return impl_->mount; }
double Backends::robot_radius_m() const { return impl_->robot_radius_m; }

}  // namespace fbn::robot
