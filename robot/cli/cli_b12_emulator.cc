// fbn b12-emulator: a simulated RWI B12 on a pseudo-terminal, for the B12 driver to talk to.
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "robot/b12/b12_config.h"
#include "robot/b12_emulator/b12_emulator.h"
#include "robot/b12_emulator/emulated_camera.h"
#include "robot/cli/cli.h"
#include "robot/cli/remote_sources.h"
#include "robot/cli/stop_signals.h"
#include "robot/remote/camera_server.h"
#include "robot/remote/endpoint.h"

namespace fbn::robot {
namespace {

struct EmulatorArgs {
  std::string camera_bind;
  std::string link;
  std::string scene;
  std::string config;
  B12FaultOptions faults;
};

// Runs the emulator's loop on a thread of its own and serves its camera on this one until a
// signal comes.
void ServeCamera(B12Emulator& emulator, const sim::Scene& scene, const remote::Endpoint& bind) {
  EmulatedCamera camera(emulator, scene);
  std::unique_ptr<remote::CameraServer> server;
  try {
    server = std::make_unique<remote::CameraServer>(camera, bind);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "fbn b12-emulator: --camera-bind: %s\n", e.what());
    throw ExitStatus(kExitInternal);
  }
  std::printf("b12-emulator: camera %dx%d on %s\n", camera.model().width_px(),
              camera.model().height_px(), server->endpoint().ToString().c_str());
  std::fflush(stdout);
  emulator.Start();
  server->Serve(StopSignals::flag());
  emulator.Stop();
  std::printf("b12-emulator: camera stopped; %d frames sent\n", server->counters().frames_sent);
}

// The emulated base's ground truth, for a test or a person to check the run against.
void PrintGroundTruth(const B12GroundTruth& truth, const sim::Scene& scene) {
  std::printf("b12-emulator: %s\n", GroundTruthText(truth.pose_W, scene.goal_W, truth.collisions,
                                                    truth.path_length_m, truth.time_s)
                                        .c_str());
}

void RunEmulator(const EmulatorArgs& args) {
  if (args.link.empty()) throw InputError("--link must name a path for the pty symlink");
  std::optional<remote::Endpoint> camera_bind;
  if (!args.camera_bind.empty())
    camera_bind = remote::BindOption(args.camera_bind, "--camera-bind");
  if (const std::string problems = ValidateB12FaultOptions(args.faults); !problems.empty()) {
    throw InputError("b12-emulator fault options: " + problems);
  }
  sim::Scene scene;
  if (!args.scene.empty()) {
    scene = sim::LoadScene(args.scene);
  } else {
    scene.name = "b12_emulator_open_floor";
    scene.room.size_x_m = 8.0;
    scene.room.size_y_m = 8.0;
  }
  B12EmulatorOptions options;
  if (!args.config.empty()) {
    try {
      options.config = LoadB12Config(args.config);
    } catch (const B12ConfigError& e) {
      throw InputError(e.what());
    }
  }
  options.link_path = args.link;
  options.faults = args.faults;
  const StopSignals signals;  // before the link exists, so a signal never strands it
  std::unique_ptr<B12Emulator> emulator;
  try {
    emulator = std::make_unique<B12Emulator>(scene, options);
  } catch (const B12LinkError& e) {
    throw InputError(std::string("b12-emulator ") + e.what());
  }
  std::printf("b12-emulator: %s -> %s, scene %s; SIGINT, SIGTERM or SIGHUP stops it\n",
              args.link.c_str(), emulator->slave_path().c_str(), scene.name.c_str());
  std::fflush(stdout);
  if (camera_bind) {
    ServeCamera(*emulator, scene, *camera_bind);
  } else {
    emulator->Run(StopSignals::flag());
  }
  PrintGroundTruth(emulator->ground_truth(), scene);
  const B12LineCounters c = emulator->counters();
  emulator.reset();  // closes the pty, removes the link
  std::printf(
      "b12-emulator: stopped; %lld commands (%lld rejected), %lld bytes in, %lld out, %lld "
      "dropped, %lld watchdog firings\n",
      static_cast<long long>(c.commands), static_cast<long long>(c.rejected_commands),
      static_cast<long long>(c.bytes_from_host), static_cast<long long>(c.bytes_to_host),
      static_cast<long long>(c.bytes_to_host_dropped), static_cast<long long>(c.watchdog_firings));
}

}  // namespace

std::string GroundTruthText(const sim::Pose2& pose_W, const Eigen::Vector2d& goal_W, int collisions,
                            double path_length_m, double time_s) {
  char text[256];
  std::snprintf(text, sizeof text,
                "ground truth: pose (%.4f, %.4f) m, %.2f deg in the scene's frame; %.4f m from the "
                "scene's goal; %d collisions; path %.4f m; %.2f s",
                pose_W.x_m, pose_W.y_m, pose_W.yaw_rad * 180.0 / M_PI,
                std::hypot(pose_W.x_m - goal_W.x(), pose_W.y_m - goal_W.y()), collisions,
                path_length_m, time_s);
  return text;
}

void AddB12EmulatorCommand(CLI::App& app) {
  auto args = std::make_shared<EmulatorArgs>();
  CLI::App* cmd = app.add_subcommand(
      "b12-emulator", "Emulate an RWI B12 base on a pseudo-terminal, driving the simulator");
  cmd->footer(
      "Opens a pty, links --link to its slave and speaks the B12 command language on it "
      "(docs/b12.md), moving a simulated B12 in wall-clock time. Runs until SIGINT/SIGTERM/SIGHUP; "
      "the link is removed on exit. --link must be absent or a stale link of a stopped emulator: "
      "anything else there is left untouched and refused (exit 2).\n"
      "With --camera-bind it also serves the emulated base's camera, for hardware in the loop "
      "(docs/real-robot.md). On exit it prints the ground truth: the base's true pose, its "
      "distance to the scene's goal, the collisions and the true path length.\n"
      "Exit status: 0 success, 2 bad input, 1 internal failure or an endpoint that cannot be "
      "bound.");
  cmd->add_option("--link", args->link, "Path of the symlink to the pty slave, e.g. /tmp/b12")
      ->required();
  cmd->add_option("--scene", args->scene, "Scene file (default: an empty 8 m x 8 m floor)");
  cmd->add_option("--config", args->config, "B12 calibration file (default: built-in values)");
  cmd->add_option("--camera-bind", args->camera_bind,
                  "Also serve the emulated base's camera (the scene's camera block, rendered from "
                  "the base's true pose) on tcp://HOST:PORT, for fbn navigate --camera remote:");
  B12FaultOptions& f = args->faults;
  cmd->add_option("--reply-delay", f.reply_delay_s,
                  "Fault injection: hold every byte to the host back this many seconds");
  cmd->add_option("--drop-probability", f.drop_probability,
                  "Fault injection: lose each byte to the host with this probability (0..1)");
  cmd->add_option("--garbage-probability", f.garbage_probability,
                  "Fault injection: after each line to the host, insert 1..8 random bytes with "
                  "this probability (0..1)");
  cmd->add_option("--fault-seed", f.seed, "Seed of the drop and garbage draws")
      ->capture_default_str();
  cmd->add_option("--close-line-at", f.close_line_at_s,
                  "Fault injection: close the line this many seconds after start");
  cmd->add_option("--line-down-for", f.line_down_s,
                  "With --close-line-at: reopen the line (same --link) after this many seconds; "
                  "negative keeps it closed")
      ->capture_default_str();
  cmd->callback([args] { RunEmulator(*args); });
}

}  // namespace fbn::robot
