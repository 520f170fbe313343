// fbn simulate: a scripted drive of the simulated B12, a rendered frame after every step.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "robot/cli/cli.h"
#include "robot/eval/artifacts.h"
#include "robot/eval/pictures.h"
#include "robot/output/output_dir.h"
#include "sim/camera_mount.h"
#include "sim/motion_script.h"
#include "sim/occupancy_grid.h"
#include "sim/renderer.h"
#include "sim/world.h"

namespace fbn::robot {
namespace {

constexpr double kTopDownPixelsPerMetre = 100.0;
constexpr double kTopDownGridResolution_m = 0.01;
constexpr int kContactSheetColumns = 3;
const cv::Scalar kGroundTruthColour(0, 160, 0);
const cv::Scalar kOdometryColour(0, 0, 220);
constexpr int kGroundTruthWidth_px = 5;
constexpr int kOdometryWidth_px = 2;

struct SimulateArgs {
  std::string scene;
  std::string script;
  std::string out;
  SceneOverrides overrides;
};

std::string StepText(const sim::MotionStep& step) {
  char buf[64];
  switch (step.kind) {
    case sim::MotionKind::kTranslate:
      std::snprintf(buf, sizeof buf, "translate %.3f m", step.value);
      break;
    case sim::MotionKind::kRotate:
      std::snprintf(buf, sizeof buf, "rotate %.1f deg", step.value * 180.0 / M_PI);
      break;
    case sim::MotionKind::kWait:
      std::snprintf(buf, sizeof buf, "wait %.2f s", step.value);
      break;
    case sim::MotionKind::kHalt:
      std::snprintf(buf, sizeof buf, "halt");
      break;
  }
  return buf;
}

void Simulate(const SimulateArgs& args) {
  const sim::Scene scene = LoadSceneWithOverrides(args.scene, args.overrides);
  const std::vector<sim::MotionStep> steps = ParseMotionOption(args.script, "--script");
  OutputDir out(args.out);

  sim::World world(scene);
  sim::Renderer renderer(scene);
  const nav::PinholeCamera& camera = renderer.camera();

  std::vector<cv::Mat> images;
  std::vector<std::string> captions;
  std::vector<Eigen::Vector2d> truth_W;
  std::vector<Eigen::Vector2d> odometry_W;
  std::string csv =
      "step,time_s,gt_x_m,gt_y_m,gt_yaw_rad,odom_x_m,odom_y_m,odom_yaw_rad,bump_mask\n";
  nlohmann::json step_json = nlohmann::json::array();

  auto record = [&](int index, const std::string& caption) {
    const std::uint64_t seed =
        sim::FrameNoiseSeed(scene.noise.seed, static_cast<std::uint64_t>(index));
    const sim::RenderedFrame frame =
        renderer.Render(sim::CameraInWorld(world.ground_truth_pose(), scene.camera),
                        world.obstacle_poses_W(), seed);
    char folder[32];
    std::snprintf(folder, sizeof folder, "frames/%02d", index);
    WriteFrame(
        out, folder, frame, camera,
        {world.ground_truth_pose(), world.odometry_pose(), world.X_WB(), world.time_s(), seed});
    images.push_back(frame.image);
    captions.push_back(caption);
    const sim::Pose2 gt = world.ground_truth_pose();
    const sim::Pose2 odo = world.odometry_pose();
    truth_W.emplace_back(gt.x_m, gt.y_m);
    odometry_W.emplace_back(odo.x_m, odo.y_m);
    char line[256];
    std::snprintf(line, sizeof line, "%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%u\n", index,
                  world.time_s(), gt.x_m, gt.y_m, gt.yaw_rad, odo.x_m, odo.y_m, odo.yaw_rad,
                  static_cast<unsigned>(world.bump_mask()));
    csv += line;
  };

  record(0, "00 start");
  std::printf("%s: %zu steps\n", scene.name.c_str(), steps.size());
  int index = 0;
  bool stopped = false;
  sim::RunMotionScript(world, steps, [&](const sim::MotionStepResult& r) {
    ++index;
    const std::string text = StepText(r.step);
    std::string outcome = "reached";
    if (r.outcome == sim::MotionOutcome::kBumped) {
      outcome = "bumped (" + std::string(r.bump->switch_name) + ")";
      stopped = true;
    } else if (r.outcome == sim::MotionOutcome::kTimeout) {
      outcome = "timeout";
      stopped = true;
    }
    std::printf("  [%d/%zu] %-20s %s at t = %.2f s, robot at (%.3f, %.3f) m, %.1f deg\n", index,
                steps.size(), text.c_str(), outcome.c_str(), r.end_time_s,
                r.ground_truth_pose_W.x_m, r.ground_truth_pose_W.y_m,
                r.ground_truth_pose_W.yaw_rad * 180.0 / M_PI);
    std::fflush(stdout);
    char caption[64];
    std::snprintf(caption, sizeof caption, "%02d %s", index, text.c_str());
    record(index, caption);
    nlohmann::json j = {{"step", text},
                        {"outcome", outcome},
                        {"end_time_s", r.end_time_s},
                        {"ground_truth_W", Pose2Json(r.ground_truth_pose_W)},
                        {"odometry_W", Pose2Json(r.odometry_pose_W)}};
    step_json.push_back(j);
  });
  WriteText(out, "trajectory.csv", csv);

  const sim::OccupancyGrid grid = sim::MakeOccupancyGrid(scene, kTopDownGridResolution_m);
  WriteImage(out, "topdown.png",
             DrawTopDown(scene, grid,
                         {{truth_W, kGroundTruthColour, "ground truth", kGroundTruthWidth_px},
                          {odometry_W, kOdometryColour, "odometry", kOdometryWidth_px}},
                         kTopDownPixelsPerMetre));
  WriteImage(out, "contact_sheet.png", ContactSheet(images, captions, kContactSheetColumns));
  const sim::Pose2 gt = world.ground_truth_pose();
  const sim::Pose2 odo = world.odometry_pose();
  WriteJson(out, "summary.json",
            {{"scene", scene.name},
             {"script", args.script},
             {"steps", step_json},
             {"completed", !stopped},
             {"collisions", world.collision_count()},
             {"bumps", world.bump_events().size()},
             {"final_ground_truth_W", Pose2Json(gt)},
             {"final_odometry_W", Pose2Json(odo)},
             {"odometry_error_m", std::hypot(gt.x_m - odo.x_m, gt.y_m - odo.y_m)},
             {"camera", CameraJson(camera)},
             {"gl_renderer", renderer.gl_renderer()}});
  out.Commit();
  std::printf("wrote %zu frames, topdown.png, contact_sheet.png, trajectory.csv into %s\n",
              images.size(), out.target().c_str());
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Drive the simulated B12 through a motion script, a frame after every step");
  cmd->footer(
      "Drives the simulated B12 through a motion script in the scene's Bullet world, rendering "
      "the camera after every step: frames/NN/ (as fbn render writes a frame), contact_sheet.png, "
      "topdown.png (ground-truth and odometry paths), trajectory.csv, summary.json. A bump stops "
      "the script (an expected outcome: exit 0, reported in summary.json).\n"
      "Exit status: 0 success, 2 bad input (nothing is written), 1 internal failure.");
  cmd->add_option("scene", args->scene, "Scene YAML file")->required();
  cmd->add_option("--script", args->script,
                  "Motion script, e.g. \"translate 1.0; rotate 90deg; translate 0.5\"")
      ->required();
  cmd->add_option("--out", args->out, kOutFolderHelp)->required();
  args->overrides.AddOptions(*cmd);
  cmd->callback([args] { Simulate(*args); });
}

}  // namespace fbn::robot
