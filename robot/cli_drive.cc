// fbn drive: a motion script through the HAL, odometry printed after each step.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "robot/cli.h"
#include "robot/drive.h"
#include "robot/sim_backend.h"

namespace fbn::robot {
namespace {

struct DriveArgs {
  std::string robot;
  std::string script;
  double step_timeout_s = 60.0;
};

constexpr double kRadToDeg = 180.0 / M_PI;

void Drive(const DriveArgs& args) {
  const std::string::size_type colon = args.robot.find(':');
  const std::string kind = args.robot.substr(0, colon);
  const std::string target = colon == std::string::npos ? "" : args.robot.substr(colon + 1);
  if (kind != "sim" || target.empty()) {
    throw InputError("--robot " + args.robot +
                     ": expected sim:SCENE_FILE (the only backend built so far is the simulator)");
  }
  if (!(args.step_timeout_s > 0.0)) throw InputError("--step-timeout must be positive seconds");
  const sim::Scene scene = sim::LoadScene(target);
  const std::vector<sim::MotionStep> steps = ParseMotionOption(args.script, "script");

  SimBackend backend(scene);
  Robot& robot = backend.robot();
  const nav::Pose2 start = robot.odometry_pose();
  std::printf("robot %s, start (%.4f, %.4f) m, %.2f deg\n", args.robot.c_str(), start.x_m,
              start.y_m, start.yaw_rad * kRadToDeg);
  int index = 0;
  DriveScript(robot, steps, {args.step_timeout_s}, [&](const DriveStepResult& r) {
    ++index;
    const nav::Pose2 truth = backend.world().ground_truth_pose();
    std::string outcome = ToString(r.result.outcome);
    if (r.result.bump) outcome += " (" + r.result.bump->switch_name + ")";
    if (!r.result.status.ok()) outcome += ": " + r.result.status.message;
    std::printf(
        "[%d/%zu] %-8s odometry (%.4f, %.4f) m, %.2f deg | ground truth (%.4f, %.4f) m, %.2f deg "
        "| t = %.2f s\n",
        index, steps.size(), outcome.c_str(), r.odometry_W.x_m, r.odometry_W.y_m,
        r.odometry_W.yaw_rad * kRadToDeg, truth.x_m, truth.y_m, truth.yaw_rad * kRadToDeg,
        backend.world().time_s());
    std::fflush(stdout);
  });
}

}  // namespace

void AddDriveCommand(CLI::App& app) {
  auto args = std::make_shared<DriveArgs>();
  CLI::App* cmd =
      app.add_subcommand("drive", "Drive a robot through a motion script, printing odometry");
  cmd->footer(
      "Runs the script through the robot HAL and prints the odometry pose after each step "
      "(and, on the simulator, the ground-truth pose). A bump or timeout ends the script; that is "
      "an outcome, not an error (exit 0).\n"
      "Exit status: 0 success, 2 bad input, 1 internal failure.");
  cmd->add_option("--robot", args->robot, "Backend: sim:SCENE_FILE (the simulated B12)")
      ->required();
  cmd->add_option("script", args->script,
                  "Motion script, e.g. \"translate 1.0; rotate 90deg; wait 1s; halt\"")
      ->required();
  cmd->add_option("--step-timeout", args->step_timeout_s,
                  "Seconds a translate, rotate or halt may take")
      ->capture_default_str();
  cmd->callback([args] { Drive(*args); });
}

}  // namespace fbn::robot
