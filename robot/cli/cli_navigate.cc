// fbn navigate: the FBN cycle on any camera and any robot behind the HAL.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "robot/cli/cli.h"
#include "robot/cli/navigator_choice.h"
#include "robot/cli/remote_sources.h"
#include "robot/cli/sources.h"
#include "robot/cli/stop_signals.h"
#include "robot/navigator/navigator.h"
#include "robot/navigator/navigator_settings.h"
#include "robot/output/output_dir.h"
#include "robot/remote/endpoint.h"
#include "robot/remote/status_link.h"
#include "robot/session/files.h"
#include "robot/session/navigation_log.h"
#include "sim/camera_mount.h"

namespace fbn::robot {
namespace {

/// Exit statuses of fbn navigate beyond the common ones (robot/common/input_error.h).
constexpr int kExitNoPath = 3;
constexpr int kExitCycleBudget = 4;
constexpr int kExitViewsUnusable = 5;
constexpr int kExitSignalBase = 128;
/// The most cycles a run may be given.
constexpr int kMaxCycles = 10000;
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kMemoryMapPixelsPerMetre = 100.0;

struct NavigateArgs {
  std::string camera;
  std::string robot;
  std::string goal;
  std::optional<std::string> camera_model;
  std::string out;
  std::optional<int> max_cycles;  ///< absent: the settings' max_cycles (20 by default)
  std::optional<double> goal_radius_m;
  NavigatorChoice navigator;
  std::string b12_config;
  double robot_radius_m = 0.17;
  std::string publish;
  bool no_panels = false;
  bool quiet = false;
};

struct Checked {
  Source camera, robot;
  Eigen::Vector2d goal_0;  ///< in the frame the odometry starts in
  NavigatorOptions options;
  std::optional<remote::Endpoint> publish;
};

Checked CheckArgs(const NavigateArgs& args) {
  Checked c{ParseSource(args.camera, "--camera", SourceRole::kCamera),
            ParseSource(args.robot, "--robot", SourceRole::kRobot), ParseGoal(args.goal, "--goal"),
            args.navigator.Resolve(), std::nullopt};
  if (args.max_cycles) {
    if (*args.max_cycles < 1 || *args.max_cycles > kMaxCycles) {
      throw InputError("--max-cycles: expected 1 to " + std::to_string(kMaxCycles) + ", found " +
                       std::to_string(*args.max_cycles));
    }
    c.options.max_cycles = *args.max_cycles;
  }
  if (args.goal_radius_m) {
    if (!(*args.goal_radius_m > 0.0) || !std::isfinite(*args.goal_radius_m)) {
      throw InputError("--goal-radius: expected metres > 0, found " +
                       std::to_string(*args.goal_radius_m));
    }
    c.options.goal_radius_m = *args.goal_radius_m;
  }
  if (!args.publish.empty()) c.publish = remote::BindOption(args.publish, "--publish");
  if (!(args.robot_radius_m > 0.0 && args.robot_radius_m < 1.0)) {
    throw InputError("--robot-radius: expected metres in (0, 1), found " +
                     std::to_string(args.robot_radius_m));
  }
  return c;
}

int ExitStatusOf(const NavigationResult& result) {
  switch (result.outcome) {
    case NavigationOutcome::kGoalReached:
      return kExitOk;
    case NavigationOutcome::kNoPath:
      return kExitNoPath;
    case NavigationOutcome::kCycleBudget:
      return kExitCycleBudget;
    case NavigationOutcome::kFault:
      return kExitInternal;
    case NavigationOutcome::kStopped:
      return kExitSignalBase + StopSignals::signal_number();
    case NavigationOutcome::kViewsUnusable:
      return kExitViewsUnusable;
  }
  return kExitInternal;
}

// "cycle  3: planned       at (1.67, -0.34) m, 12°; goal 3.10 m away" in the start frame.
std::string CycleText(const CycleRecord& record, const nav::Pose2& start_W,
                      const Eigen::Vector2d& goal_0) {
  const nav::Pose2 p = nav::PoseInFrame(start_W, record.odometry_start_W);
  char line[200];
  std::snprintf(line, sizeof line, "cycle %2d: %-13s at (%.2f, %.2f) m, %4.0f°; goal %.2f m away",
                record.index, ToString(record.kind), p.x_m, p.y_m, p.yaw_rad * kRadToDeg,
                (goal_0 - Eigen::Vector2d(p.x_m, p.y_m)).norm());
  if (record.bump) return std::string(line) + "; bumped (" + record.bump->switch_name + ")";
  return line;
}

// What the simulator's ground truth says of the run (metrics only; the navigator never saw it).
nlohmann::json GroundTruthJson(SimBackend& sim, const std::vector<Eigen::Vector2d>& truth_W,
                               const nav::Pose2& start_W, const Eigen::Vector2d& goal_W) {
  const nav::Pose2 final_W = sim.world().ground_truth_pose();
  return {{"collisions", sim.world().collision_count()},
          {"path_length_m", PolylineLength_m(truth_W)},
          {"final_pose_W", Pose2Json(final_W)},
          {"final_pose_start_frame", Pose2Json(nav::PoseInFrame(start_W, final_W))},
          {"final_distance_to_goal_m", (Eigen::Vector2d(final_W.x_m, final_W.y_m) - goal_W).norm()},
          {"simulated_time_s", sim.world().time_s()}};
}

void WriteReport(OutputDir& out, const nlohmann::json& metrics, const Navigator& navigator,
                 const TrackingRobot& robot, const NavigationLog& log,
                 const Eigen::Vector2d& goal_W) {
  WriteImage(out, "memory.png",
             MemoryMapPicture(navigator.floor_memory(), robot.odometry_W(), log.planned_W(),
                              log.aims_W(), goal_W, kMemoryMapPixelsPerMetre));
  WriteJson(out, "metrics.json", metrics);
  const bool reached = metrics["outcome"] == "goal_reached";
  std::ostringstream headline;
  headline << "<p class=\"" << (reached ? "ok" : "bad") << "\">"
           << XmlEscape(metrics["outcome"].get<std::string>()) << " after "
           << metrics["cycles"].get<int>() << " cycles, " << metrics["bumps"].get<int>()
           << " bumps. Camera " << XmlEscape(metrics["camera"].get<std::string>()) << ", robot "
           << XmlEscape(metrics["robot"].get<std::string>()) << ".</p>";
  const std::string figures =
      "<div class=\"maps\"><figure><h2>Floor memory</h2><img src=\"memory.png\" alt=\"floor "
      "memory\"><figcaption>The odometry frame from above: floor seen free green, obstacles red, "
      "unknown grey; odometry red, plan waypoints orange, the start blue, the goal a "
      "cross.</figcaption></figure></div>\n";
  WriteText(out, "report.html",
            RunReportHtml(metrics, "fbn navigate", headline.str(),
                          {"goal_start_frame", "final_odometry_start_frame",
                           "odometry_path_length_m", "wall_time_s"},
                          figures));
}

// A cycle's status for the stream (--publish): poses in the start frame, the eight panels as PNG
// (those the log wrote, else encoded here).
remote::CycleStatus StatusOf(const CycleRecord& record, const nav::Pose2& odometry_0,
                             const Eigen::Vector2d& goal_0, const NavigationLog& log,
                             const nav::PinholeCamera& camera, int plan_downsample) {
  remote::CycleStatus status{
      record.index, ToString(record.kind), odometry_0, "running", goal_0, {}};
  if (!log.last_panels_png().empty()) {
    for (const auto& [caption, png] : log.last_panels_png())
      status.panels.push_back({caption, png});
  } else if (!record.frame2.image.empty()) {
    for (const auto& [caption, image] : CyclePanels(record, camera, plan_downsample)) {
      status.panels.push_back({caption, EncodeImage(caption + ".png", image)});
    }
  }
  return status;
}

// The publisher of --publish, bound before anything else so subscribers can join meanwhile;
// exit 1 naming the endpoint when it cannot bind.
std::unique_ptr<remote::StatusPublisher> BindPublisher(const std::optional<remote::Endpoint>& at,
                                                       bool quiet) {
  if (!at) return nullptr;
  std::unique_ptr<remote::StatusPublisher> publisher;
  try {
    publisher = std::make_unique<remote::StatusPublisher>(*at);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "fbn navigate: --publish: %s\n", e.what());
    throw ExitStatus(kExitInternal);
  }
  if (!quiet) std::printf("navigate: publishing on %s\n", publisher->endpoint().ToString().c_str());
  return publisher;
}

void Navigate(const NavigateArgs& args) {
  const Checked c = CheckArgs(args);
  const std::unique_ptr<remote::StatusPublisher> publisher = BindPublisher(c.publish, args.quiet);
  std::optional<OutputDir> out;
  if (!args.out.empty()) out.emplace(args.out);
  BackendOptions backend_options{args.camera_model, args.b12_config, args.robot_radius_m};
  Backends backends(c.camera, c.robot, backend_options);
  for (const HalStatus& s : {backends.robot_status(), backends.camera_status()}) {
    if (!s.ok()) {
      std::fprintf(stderr, "fbn navigate: %s\n", s.message.c_str());
      throw ExitStatus(kExitInternal);
    }
  }
  const auto wall_start = std::chrono::steady_clock::now();
  std::vector<Eigen::Vector2d> truth_W;
  SimBackend* sim = backends.sim();
  TrackingRobot robot(backends.robot(), [&] {
    if (sim == nullptr) return;
    const nav::Pose2 gt = sim->world().ground_truth_pose();
    truth_W.emplace_back(gt.x_m, gt.y_m);
  });
  const StopSignals signals(&robot);
  Camera& camera = backends.camera();
  Navigator navigator(camera, robot,
                      {sim::CameraInRobot(backends.camera_mount()), backends.robot_radius_m()},
                      c.options);
  const nav::Pose2 start_W = robot.odometry_pose();
  const Eigen::Vector2d goal_W = nav::PointToWorld(start_W, c.goal_0);
  if (!args.quiet) {
    std::printf(
        "navigate: camera %s, robot %s, goal (%.2f, %.2f) m from the start, at most %d "
        "cycles; Ctrl-C halts the robot\n",
        c.camera.text.c_str(), c.robot.text.c_str(), c.goal_0.x(), c.goal_0.y(),
        c.options.max_cycles);
    std::fflush(stdout);
  }
  NavigationLog log(out ? &*out : nullptr, camera.model(), navigator.options().plan_downsample,
                    !args.no_panels);
  const NavigationResult result = navigator.Run(
      goal_W,
      [&](const CycleRecord& record) {
        log.Add(record);
        if (publisher) {
          publisher->Publish(StatusOf(record, nav::PoseInFrame(start_W, robot.odometry_pose()),
                                      c.goal_0, log, camera.model(),
                                      navigator.options().plan_downsample));
        }
        if (!args.quiet) {
          std::printf("  %s\n", CycleText(record, start_W, c.goal_0).c_str());
          std::fflush(stdout);
        }
      },
      &StopSignals::flag());
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  nlohmann::json metrics = log.Metrics(result, robot, wall_s);
  const nav::Pose2 final_0 = nav::PoseInFrame(start_W, robot.odometry_pose());
  if (publisher) {
    publisher->Publish({result.cycles, "end", final_0, ToString(result.outcome), c.goal_0, {}});
  }
  metrics.update({{"camera", c.camera.text},
                  {"robot", c.robot.text},
                  {"planner", c.options.planner},
                  {"navigator_settings", NavigatorSettingsJson(c.options)},
                  {"goal_start_frame", {c.goal_0.x(), c.goal_0.y()}},
                  {"start_odometry_W", Pose2Json(start_W)},
                  {"final_odometry_start_frame", Pose2Json(final_0)}});
  if (sim != nullptr) metrics["ground_truth"] = GroundTruthJson(*sim, truth_W, start_W, goal_W);
  if (out) {
    WriteReport(*out, metrics, navigator, robot, log, goal_W);
    out->Commit();
  }
  const int status = ExitStatusOf(result);
  std::printf("navigate: %s after %d cycles, %d bumps, at (%.2f, %.2f) m, odometry path %.2f m%s\n",
              ToString(result.outcome), result.cycles, result.bumps, final_0.x_m, final_0.y_m,
              metrics["odometry_path_length_m"].get<double>(),
              out ? (", report " + out->target().string() + "/report.html").c_str() : "");
  if (result.halt_latency_s >= 0.0) {
    const std::string halt =
        result.halt_status.ok() ? "halt sent" : "halt failed: " + result.halt_status.message;
    std::printf("navigate: the robot was halted %.1f ms after the run noticed the %s (%s)\n",
                1e3 * result.halt_latency_s,
                result.outcome == NavigationOutcome::kStopped ? "stop" : "fault", halt.c_str());
  }
  std::fflush(stdout);
  if (!result.status.ok()) {
    std::fprintf(stderr, "fbn navigate: %s\n", result.status.message.c_str());
  }
  if (status != kExitOk) throw ExitStatus(status);
}

}  // namespace

void AddNavigateCommand(CLI::App& app) {
  auto args = std::make_shared<NavigateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "navigate", "Navigate to a goal with the FBN cycle on any camera and robot (the HAL)");
  cmd->footer(
      "SRC: sim:SCENE (the simulator; one simulated world behind camera and robot, its ground "
      "truth used for metrics only), video:FILE, v4l2:/dev/videoN (cameras), b12:DEVICE (an RWI "
      "B12 on a serial line), remote:tcp://HOST:PORT (fbn camera-server / robot-server).\n"
      "The goal is in metres in the frame the odometry starts in (x ahead, y left). Prints one "
      "line per cycle. With --out writes metrics.json, report.html, memory.png and cycles/NN/ "
      "with the eight panels (docs/cli.md). A bump halts the robot (the run backs off and goes "
      "on); a robot fault or a cycle without a fresh frame halts it and ends the run; SIGINT "
      "(Ctrl-C) or SIGTERM halts it before exit.\n"
      "Exit status: 0 goal reached; 3 no path; 4 cycle budget spent; 5 the views were unusable "
      "(too dark or too plain to see); 1 a camera, robot or link "
      "failure (named on stderr) or an internal failure; 2 bad input (nothing is moved or "
      "written); 128+N stopped by signal N (130 Ctrl-C, 143 SIGTERM).");
  cmd->add_option("--camera", args->camera, "Camera SRC")->required();
  cmd->add_option("--robot", args->robot, "Robot SRC")->required();
  cmd->add_option("--goal", args->goal, "Goal X,Y in metres, in the start frame, e.g. 5,0")
      ->required();
  cmd->add_option("--camera-model", args->camera_model,
                  "File with a camera block as scene files write it (model, resolution, mount); "
                  "for video:, v4l2: and remote: cameras (default: the WAT-902A block)");
  cmd->add_option("--out", args->out, kOutFolderHelp);
  cmd->add_option("--max-cycles", args->max_cycles,
                  "Cycles before giving up (default: the settings' max_cycles, 20)");
  cmd->add_option("--goal-radius", args->goal_radius_m,
                  "The goal counts as reached within this many metres of the odometry (default: "
                  "the settings' goal_radius_m, 0.25)");
  args->navigator.AddOptions(*cmd);
  cmd->add_option("--b12-config", args->b12_config,
                  "B12 calibration file for b12: (robot/b12/b12.yaml; default: built-in values)");
  cmd->add_option("--robot-radius", args->robot_radius_m,
                  "The robot's radius in metres for b12: and remote: robots (sim: uses the "
                  "scene's)")
      ->capture_default_str();
  cmd->add_option("--publish", args->publish,
                  "Publish each cycle's status and its eight panels on tcp://HOST:PORT (ZeroMQ "
                  "PUB, docs/remote.md), and a last status with the outcome");
  cmd->add_flag("--no-panels", args->no_panels, "Skip the per-cycle panel pictures in --out");
  cmd->add_flag("--quiet", args->quiet, "Print only the last line and errors");
  cmd->callback([args] { Navigate(*args); });
}

}  // namespace fbn::robot
