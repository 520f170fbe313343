// fbn camera-server and fbn robot-server: the paper's image acquisition and robot command
// daemons, serving any HAL camera or robot over ZeroMQ (docs/remote.md).
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "robot/cli/cli.h"
#include "robot/cli/remote_sources.h"
#include "robot/cli/sim_follow_camera.h"
#include "robot/cli/sources.h"
#include "robot/cli/stop_signals.h"
#include "robot/remote/camera_server.h"
#include "robot/remote/endpoint.h"
#include "robot/remote/robot_server.h"
#include "robot/session/navigation_log.h"

namespace fbn::robot {
namespace {

struct ServerArgs {
  std::string source;
  std::string follow;
  std::string bind;
  std::optional<std::string> camera_model;
  std::string b12_config;
  double heartbeat_timeout_s = 0.3;
  bool quiet = false;
};

remote::LinkLog LogTo(const char* command, bool quiet) {
  if (quiet) return {};
  return [command](const std::string& line) {
    std::printf("%s: %s\n", command, line.c_str());
    std::fflush(stdout);
  };
}

// Fails with exit 1 naming the source when it is not answering.
void RequireOk(const HalStatus& status, const char* command) {
  if (status.ok()) return;
  std::fprintf(stderr, "fbn %s: %s\n", command, status.message.c_str());
  throw ExitStatus(kExitInternal);
}

void ServeCamera(const ServerArgs& args) {
  const Source source = ParseSource(args.source, "--camera", SourceRole::kCamera);
  const remote::Endpoint bind = remote::BindOption(args.bind, "--bind");
  if (source.scheme == Source::Scheme::kRemote) {
    throw InputError("--camera " + args.source + ": a camera server serves a local camera");
  }
  std::unique_ptr<Backends> backends;
  std::unique_ptr<Camera> follower;
  Camera* camera = nullptr;
  if (!args.follow.empty()) {
    if (source.scheme != Source::Scheme::kSim) {
      throw InputError("--follow: only a sim: camera follows a robot server's simulated base");
    }
    if (args.camera_model) {
      throw InputError("--camera-model: a sim: camera renders with its scene's camera block");
    }
    const remote::EndpointParse robot = remote::ParseEndpoint(args.follow);
    if (!robot.endpoint) throw InputError("--follow " + robot.problem);
    follower = std::make_unique<SimFollowCamera>(sim::LoadScene(source.target), *robot.endpoint);
    camera = follower.get();
  } else {
    // A simulated camera rides on its world's robot, which stands still here: the server shows
    // the scene from the start pose.
    std::optional<Source> robot;
    if (source.scheme == Source::Scheme::kSim) robot = source;
    backends =
        std::make_unique<Backends>(source, robot, BackendOptions{args.camera_model, "", 0.17});
    RequireOk(backends->camera_status(), "camera-server");
    camera = &backends->camera();
  }
  const StopSignals signals;
  std::unique_ptr<remote::CameraServer> bound;
  try {
    bound = std::make_unique<remote::CameraServer>(
        *camera, bind, remote::CameraServerOptions{.log = LogTo("camera-server", args.quiet)});
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "fbn camera-server: %s\n", e.what());
    throw ExitStatus(kExitInternal);
  }
  remote::CameraServer& server = *bound;
  const nav::PinholeCamera& model = camera->model();
  std::printf("camera-server: %s on %s, %dx%d, %s clock; SIGINT or SIGTERM stops it\n",
              source.text.c_str(), server.endpoint().ToString().c_str(), model.width_px(),
              model.height_px(), ToString(camera->clock()));
  std::fflush(stdout);
  server.Serve(StopSignals::flag());
  const remote::CameraServerCounters c = server.counters();
  std::printf(
      "camera-server: stopped; %d frames sent, %d grab failures, %d malformed, %d of "
      "another protocol version\n",
      c.frames_sent, c.grab_failures, c.malformed, c.wrong_version);
}

void ServeRobot(const ServerArgs& args) {
  const Source source = ParseSource(args.source, "--robot", SourceRole::kRobot);
  const remote::Endpoint bind = remote::BindOption(args.bind, "--bind");
  if (source.scheme == Source::Scheme::kRemote) {
    throw InputError("--robot " + args.source + ": a robot server serves a local robot");
  }
  remote::RobotServerOptions options;
  options.heartbeat_timeout_s = args.heartbeat_timeout_s;
  options.log = LogTo("robot-server", args.quiet);
  try {
    remote::ValidateRobotServerOptions(options);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("--heartbeat-timeout: ") + e.what());
  }
  Backends backends(std::nullopt, source, {std::nullopt, args.b12_config, 0.17});
  RequireOk(backends.robot_status(), "robot-server");
  SimBackend* sim = backends.sim();
  // The true path of a simulated base, for the ground truth printed at the end.
  double path_m = 0.0;
  nav::Pose2 last_W = sim ? sim->world().ground_truth_pose() : nav::Pose2{};
  TrackingRobot robot(backends.robot(), [&] {
    if (sim == nullptr) return;
    const nav::Pose2 p = sim->world().ground_truth_pose();
    path_m += std::hypot(p.x_m - last_W.x_m, p.y_m - last_W.y_m);
    last_W = p;
  });
  if (sim != nullptr) {
    // Ground truth for a camera server's --follow (simulation only; a navigator never asks).
    options.sim_truth = [sim]() -> std::optional<remote::SimTruth> {
      const sim::World& world = sim->world();
      return remote::SimTruth{world.ground_truth_pose(), world.time_s(), world.obstacle_poses_W()};
    };
  }
  const StopSignals signals(&robot);
  std::unique_ptr<remote::RobotServer> bound;
  try {
    bound = std::make_unique<remote::RobotServer>(robot, bind, options);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "fbn robot-server: %s\n", e.what());
    throw ExitStatus(kExitInternal);
  }
  remote::RobotServer& server = *bound;
  std::printf("robot-server: %s on %s, heartbeat timeout %.2f s; SIGINT or SIGTERM stops it\n",
              source.text.c_str(), server.endpoint().ToString().c_str(),
              options.heartbeat_timeout_s);
  std::fflush(stdout);
  server.Serve(StopSignals::flag());
  robot.Halt();
  const remote::RobotServerCounters c = server.counters();
  std::printf(
      "robot-server: stopped, robot halted; %d commands, %d heartbeat halts, %d "
      "malformed, %d of another protocol version\n",
      c.commands, c.heartbeat_halts, c.malformed, c.wrong_version);
  if (sim != nullptr) {
    const sim::World& world = sim->world();
    std::printf("robot-server: %s\n",
                GroundTruthText(world.ground_truth_pose(), backends.scene().goal_W,
                                world.collision_count(), path_m, world.time_s())
                    .c_str());
  }
}

constexpr const char* kBindHelp =
    "Where to listen: tcp://HOST:PORT (HOST * for every interface; PORT 0 for a free port, "
    "printed at start)";

}  // namespace

void AddServerCommands(CLI::App& app) {
  auto camera = std::make_shared<ServerArgs>();
  CLI::App* c = app.add_subcommand(
      "camera-server", "Serve a camera over ZeroMQ: the paper's image acquisition daemon");
  c->footer(
      "Serves --camera (sim:SCENE, video:FILE, v4l2:/dev/videoN) to fbn navigate --camera "
      "remote:tcp://HOST:PORT: a frame per request, captured when asked, with its timestamp, "
      "size and camera model (docs/remote.md). A sim: camera shows its scene from the start pose, "
      "or with --follow from the base of an fbn robot-server on the same scene. Runs until SIGINT "
      "or SIGTERM.\n"
      "Exit status: 0 stopped by a signal, 2 bad input, 1 the camera cannot be opened or the "
      "endpoint bound.");
  c->add_option("--camera", camera->source, "Camera SRC")->required();
  c->add_option("--bind", camera->bind, kBindHelp)->required();
  c->add_option("--follow", camera->follow,
                "With a sim: camera: render from the simulated base of the fbn robot-server at "
                "tcp://HOST:PORT (its ground truth), as a camera riding on it");
  c->add_option("--camera-model", camera->camera_model,
                "Camera block file (model, resolution) for video: and v4l2: cameras");
  c->add_flag("--quiet", camera->quiet, "Print only the start and stop lines");
  c->callback([camera] { ServeCamera(*camera); });

  auto robot = std::make_shared<ServerArgs>();
  CLI::App* r = app.add_subcommand("robot-server",
                                   "Serve a robot over ZeroMQ: the paper's robot command daemon");
  r->footer(
      "Serves --robot (sim:SCENE, b12:DEVICE) to one fbn navigate --robot remote:tcp://HOST:PORT "
      "at a time. Halts the robot when its client's heartbeat (every 0.1 s) is silent for "
      "--heartbeat-timeout, and when it stops (docs/remote.md). Runs until SIGINT or SIGTERM.\n"
      "Exit status: 0 stopped by a signal, 2 bad input, 1 the robot is not reachable or the "
      "endpoint cannot be bound.");
  r->add_option("--robot", robot->source, "Robot SRC")->required();
  r->add_option("--bind", robot->bind, kBindHelp)->required();
  r->add_option("--b12-config", robot->b12_config, "B12 calibration file for b12:");
  r->add_option("--heartbeat-timeout", robot->heartbeat_timeout_s,
                "Seconds of client silence after which the robot is halted, at most 0.3")
      ->capture_default_str();
  r->add_flag("--quiet", robot->quiet, "Print only the start and stop lines");
  r->callback([robot] { ServeRobot(*robot); });
}

}  // namespace fbn::robot
