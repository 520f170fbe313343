// fbn drive: a motion script through the HAL, odometry printed after each step.
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "robot/b12/b12_config.h"
#include "robot/b12/b12_driver.h"
#include "robot/cli/cli.h"
#include "robot/hal/drive.h"
#include "robot/sim_backend/sim_backend.h"

namespace fbn::robot {
namespace {

struct DriveArgs {
  std::string robot;
  std::string script;
  double step_timeout_s = 60.0;
  std::string b12_config;
};

constexpr double kRadToDeg = 180.0 / M_PI;

void PrintStart(const std::string& robot, const nav::Pose2& start) {
  std::printf("robot %s, start (%.4f, %.4f) m, %.2f deg\n", robot.c_str(), start.x_m, start.y_m,
              start.yaw_rad * kRadToDeg);
}

std::string OutcomeText(const DriveStepResult& r) {
  std::string outcome = ToString(r.result.outcome);
  if (r.result.bump) outcome += " (" + r.result.bump->switch_name + ")";
  if (!r.result.status.ok()) outcome += ": " + r.result.status.message;
  return outcome;
}

void DriveSim(const DriveArgs& args, const std::string& scene_file,
              const std::vector<sim::MotionStep>& steps) {
  const sim::Scene scene = sim::LoadScene(scene_file);
  SimBackend backend(scene);
  Robot& robot = backend.robot();
  PrintStart(args.robot, robot.odometry_pose());
  int index = 0;
  DriveScript(robot, steps, {args.step_timeout_s}, [&](const DriveStepResult& r) {
    ++index;
    const nav::Pose2 truth = backend.world().ground_truth_pose();
    std::printf(
        "[%d/%zu] %-8s odometry (%.4f, %.4f) m, %.2f deg | ground truth (%.4f, %.4f) m, %.2f deg "
        "| t = %.2f s\n",
        index, steps.size(), OutcomeText(r).c_str(), r.odometry_W.x_m, r.odometry_W.y_m,
        r.odometry_W.yaw_rad * kRadToDeg, truth.x_m, truth.y_m, truth.yaw_rad * kRadToDeg,
        backend.world().time_s());
    std::fflush(stdout);
  });
}

/// Exit status 1 when the line never comes up or a step faults: the hardware failed, the input
/// was fine. Either is said on stderr as what it is (no "internal error").
void DriveB12(const DriveArgs& args, const std::string& device,
              const std::vector<sim::MotionStep>& steps) {
  B12RobotOptions options;
  if (!args.b12_config.empty()) {
    try {
      options.config = LoadB12Config(args.b12_config);
    } catch (const B12ConfigError& e) {
      throw InputError(e.what());
    }
  }
  B12Robot robot(device, options);
  if (!robot.health().connected) {
    std::fprintf(stderr, "fbn drive: B12 not reachable: %s\n", robot.health().detail.c_str());
    throw ExitStatus(kExitInternal);
  }
  PrintStart(args.robot, robot.odometry_pose());
  int index = 0;
  std::string fault;
  DriveScript(robot, steps, {args.step_timeout_s}, [&](const DriveStepResult& r) {
    ++index;
    if (r.result.outcome == MotionOutcome::kFault && fault.empty()) {
      fault = "step " + std::to_string(index) + ": " + ToString(r.result.status.error) + ": " +
              r.result.status.message;
    }
    std::printf("[%d/%zu] %-8s odometry (%.4f, %.4f) m, %.2f deg\n", index, steps.size(),
                OutcomeText(r).c_str(), r.odometry_W.x_m, r.odometry_W.y_m,
                r.odometry_W.yaw_rad * kRadToDeg);
    std::fflush(stdout);
  });
  if (!fault.empty()) {
    const bool halt_sent = !robot.fault_events().empty() && robot.fault_events().back().halt_sent;
    std::fprintf(stderr, "fbn drive: B12 fault at %s; %s\n", fault.c_str(),
                 halt_sent ? "the driver sent TH RH"
                           : "no halt could be sent, the base's watchdog (WD) stops it");
    throw ExitStatus(kExitInternal);
  }
}

void Drive(const DriveArgs& args) {
  const std::string::size_type colon = args.robot.find(':');
  const std::string kind = args.robot.substr(0, colon);
  const std::string target = colon == std::string::npos ? "" : args.robot.substr(colon + 1);
  if ((kind != "sim" && kind != "b12") || target.empty()) {
    throw InputError("--robot " + args.robot + ": expected sim:SCENE_FILE or b12:DEVICE");
  }
  if (!(args.step_timeout_s > 0.0 && args.step_timeout_s <= kMaxStepTimeout_s)) {
    throw InputError("--step-timeout: expected seconds in (0, " +
                     std::to_string(static_cast<int>(kMaxStepTimeout_s)) + "], found " +
                     std::to_string(args.step_timeout_s));
  }
  const std::vector<sim::MotionStep> steps = ParseMotionOption(args.script, "script");
  if (kind == "sim") {
    DriveSim(args, target, steps);
  } else {
    DriveB12(args, target, steps);
  }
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
      "Exit status: 0 success, 2 bad input, 1 the B12 was not reachable or faulted (said on "
      "stderr) or an internal failure.");
  cmd->add_option("--robot", args->robot,
                  "Backend: sim:SCENE_FILE (the simulated B12) or b12:DEVICE (an RWI B12 on a "
                  "serial line, e.g. b12:/dev/ttyUSB0 or the link of fbn b12-emulator)")
      ->required();
  cmd->add_option("script", args->script,
                  "Motion script, e.g. \"translate 1.0; rotate 90deg; wait 1s; halt\"")
      ->required();
  cmd->add_option("--step-timeout", args->step_timeout_s,
                  "Seconds a translate, rotate or halt may take, at most " +
                      std::to_string(static_cast<int>(kMaxStepTimeout_s)))
      ->capture_default_str();
  cmd->add_option("--b12-config", args->b12_config,
                  "B12 calibration file (robot/b12/b12.yaml; default: built-in values)");
  cmd->callback([args] { Drive(*args); });
}

}  // namespace fbn::robot
