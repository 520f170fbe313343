#pragma once
/// @file
/// The `--camera SRC` and `--robot SRC` of fbn navigate, fbn camera-server and fbn robot-server
/// (docs/cli.md, "Sources"): which backend stands behind the HAL.
///
///   sim:SCENE           the simulator (one simulated world behind both when camera and robot
///                       name the same scene; its ground truth is for metrics only)
///   video:FILE          a video file as a camera
///   v4l2:DEVICE         a V4L2 camera, /dev/videoN
///   b12:DEVICE          an RWI B12 on a serial line (or fbn b12-emulator's link)
///   remote:tcp://H:P    a camera or robot served by fbn camera-server / robot-server

#include <memory>
#include <optional>
#include <string>

#include "robot/hal/hal.h"
#include "robot/sim_backend/sim_backend.h"
#include "sim/scene.h"

namespace fbn::robot {

enum class SourceRole { kCamera, kRobot };

struct Source {
  enum class Scheme { kSim, kVideo, kV4l2, kB12, kRemote };
  Scheme scheme = Scheme::kSim;
  std::string target;  ///< what follows "scheme:"
  std::string text;    ///< the SRC as given
};

/// Parses SRC given to `option` (e.g. "--camera") for `role` and checks what can be checked
/// before anything is opened: a known scheme the role takes, a non-empty target, an existing
/// file (sim:, video:) or device (v4l2:, b12:), a well-formed endpoint (remote:). Throws
/// InputError naming the option and the SRC otherwise.
Source ParseSource(const std::string& text, const std::string& option, SourceRole role);

/// Parses "X,Y" (two finite numbers, metres) given to `option`; throws InputError otherwise.
Eigen::Vector2d ParseGoal(const std::string& text, const std::string& option);

struct BackendOptions {
  /// A file with a camera block laid out as in a scene file (sim::LoadCameraBlock): the model,
  /// the resolution and the mount of a video:, v4l2: or remote: camera. Refused with a sim:
  /// camera, whose scene's camera block is the model.
  std::optional<std::string> camera_model_file;
  /// The B12 calibration file for b12: (empty: the built-in values).
  std::string b12_config_file;
  /// The robot's radius where no scene gives it (b12:, remote:), metres.
  double robot_radius_m = 0.17;
};

/// The camera and robot behind two SRCs, built and owned together.
class Backends {
 public:
  /// Builds both. Throws InputError for bad input (a camera model file that does not read, a
  /// sim: camera without the sim: robot of the same scene, --camera-model with a sim: camera, a
  /// B12 calibration file that does not read) and sim::SceneError for a bad scene. A device or
  /// server that does not answer is no exception: camera_status() / robot_status() say so.
  /// Either SRC may be absent (a server serves one). When the robot does not answer, the camera
  /// is not opened: camera() is then not to be called.
  Backends(const std::optional<Source>& camera, const std::optional<Source>& robot,
           const BackendOptions& options);
  ~Backends();
  Backends(const Backends&) = delete;
  Backends& operator=(const Backends&) = delete;

  Camera& camera();
  Robot& robot();
  /// Ok when the camera (robot) is open and answering; otherwise what is wrong, naming it.
  HalStatus camera_status() const;
  HalStatus robot_status() const;

  /// The simulator, when a sim: SRC stands behind the robot (for ground-truth metrics only).
  SimBackend* sim();
  /// Its scene (valid when sim() is set).
  const sim::Scene& scene() const;
  /// The camera's mount and model name: the sim: scene's camera block, --camera-model's, or the
  /// default WAT-902A block.
  const sim::CameraMountSpec& camera_mount() const;
  /// The robot's radius: the sim: scene's, else BackendOptions::robot_radius_m.
  double robot_radius_m() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot
