// fbn render: one frame, or a before/after pair with its exact optical flow.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "nav/flow_color.h"
#include "nav/flow_io.h"
#include "robot/cli/cli.h"
#include "robot/common/whole_number.h"
#include "robot/eval/artifacts.h"
#include "robot/output/output_dir.h"
#include "sim/camera_mount.h"
#include "sim/ground_truth.h"
#include "sim/motion_script.h"
#include "sim/renderer.h"
#include "sim/world.h"

namespace fbn::robot {
namespace {

struct RenderArgs {
  std::string scene;
  std::string out;
  std::string motion;
  bool motion_given = false;  ///< --motion was on the command line (even as "")
  SceneOverrides overrides;
};

const char* OutcomeName(sim::MotionOutcome outcome) {
  switch (outcome) {
    case sim::MotionOutcome::kReached:
      return "reached";
    case sim::MotionOutcome::kBumped:
      return "bumped";
    case sim::MotionOutcome::kTimeout:
      return "timeout";
  }
  return "?";
}

const char* KindName(sim::MotionKind kind) {
  switch (kind) {
    case sim::MotionKind::kTranslate:
      return "translate";
    case sim::MotionKind::kRotate:
      return "rotate";
    case sim::MotionKind::kHalt:
      return "halt";
    case sim::MotionKind::kWait:
      return "wait";
  }
  return "?";
}

FrameInfo InfoOf(const sim::World& world, std::uint64_t noise_seed) {
  return {world.ground_truth_pose(), world.odometry_pose(), world.X_WB(), world.time_s(),
          noise_seed};
}

sim::RenderedFrame RenderNow(sim::Renderer& renderer, const sim::World& world,
                             std::uint64_t noise_seed) {
  const sim::Scene& scene = world.scene();
  const std::vector<Eigen::Isometry3d> X_WO = world.obstacle_poses_W();
  return renderer.Render(sim::CameraInWorld(world.ground_truth_pose(), scene.camera), X_WO,
                         noise_seed);
}

void Render(const RenderArgs& args) {
  const sim::Scene scene = LoadSceneWithOverrides(args.scene, args.overrides);
  std::vector<sim::MotionStep> steps;
  if (args.motion_given) steps = ParseMotionOption(args.motion, "--motion");
  OutputDir out(args.out);

  sim::World world(scene);
  sim::Renderer renderer(scene);
  const nav::PinholeCamera& camera = renderer.camera();
  const std::uint64_t seed0 = sim::FrameNoiseSeed(scene.noise.seed, 0);
  const sim::RenderedFrame before = RenderNow(renderer, world, seed0);

  if (steps.empty()) {
    WriteFrame(out, "", before, camera, InfoOf(world, seed0));
    out.Commit();
    std::printf("rendered %s (%dx%d, %s) into %s\n", scene.name.c_str(), camera.width_px(),
                camera.height_px(), renderer.gl_renderer().c_str(), out.target().c_str());
    return;
  }

  const FrameInfo info0 = InfoOf(world, seed0);
  const std::vector<sim::MotionStepResult> results = sim::RunMotionScript(world, steps);
  const std::uint64_t seed1 = sim::FrameNoiseSeed(scene.noise.seed, 1);
  const sim::RenderedFrame after = RenderNow(renderer, world, seed1);
  WriteFrame(out, "before", before, camera, info0);
  WriteFrame(out, "after", after, camera, InfoOf(world, seed1));

  const cv::Mat flow = sim::FlowFromDepth(before.depth_m, camera, before.X_WC, after.X_WC);
  const cv::Mat occluded =
      sim::OcclusionMask(flow, before.depth_m, after.depth_m, camera, before.X_WC, after.X_WC);
  out.Write("flow_gt.flo", nav::EncodeFlo(flow));
  WriteImage(out, "flow_gt.png", nav::FlowToColor(flow));
  WriteImage(out, "occlusion.png", occluded);

  // The motion between the views as the navigation core sees it: X₂ = R·X₁ + T.
  const Eigen::Isometry3d X_C2C1 = after.X_WC.inverse() * before.X_WC;
  nlohmann::json step_json = nlohmann::json::array();
  bool bumped = false;
  for (const sim::MotionStepResult& r : results) {
    nlohmann::json j = {{"kind", KindName(r.step.kind)},
                        {"value", r.step.value},
                        {"outcome", OutcomeName(r.outcome)},
                        {"end_time_s", r.end_time_s},
                        {"ground_truth_W", Pose2Json(r.ground_truth_pose_W)},
                        {"odometry_W", Pose2Json(r.odometry_pose_W)}};
    if (r.bump) {
      j["bump"] = {{"switch", std::string(r.bump->switch_name)}, {"time_s", r.bump->time_s}};
      bumped = true;
    }
    step_json.push_back(j);
  }
  WriteJson(out, "motion.json",
            {{"script", args.motion},
             {"steps", step_json},
             {"completed", results.size() == steps.size() && !bumped},
             {"X_C2C1", PoseJson(X_C2C1)},
             {"baseline_m", X_C2C1.translation().norm()},
             {"convention", "X2 = R*X1 + T with R, T the rotation and translation of X_C2C1"}});
  out.Commit();
  std::printf("rendered %s before and after \"%s\" (baseline %.4f m%s) into %s\n",
              scene.name.c_str(), args.motion.c_str(), X_C2C1.translation().norm(),
              bumped ? ", stopped by a bump" : "", out.target().c_str());
}

}  // namespace

void SceneOverrides::AddOptions(CLI::App& command) {
  command.add_option("--resolution", resolution,
                     "Camera image size WIDTHxHEIGHT, one of " + sim::SupportedResolutionsText() +
                         " (default: the scene's)");
  command.add_option("--seed", seed,
                     "Noise seed, a whole number in [0, 2^64 - 1] (default: the scene's "
                     "noise.seed)");
  command.add_option("--noise", image_sigma,
                     "Image noise sigma in grey levels, 0 to 255 (default: the scene's; 0 = "
                     "noise-free)");
  command.add_option("--odometry-noise", odometry_noise,
                     "T,R: the odometry's random-walk noise, T metres per sqrt(m) driven and R "
                     "radians per sqrt(rad) turned, each 0 to 1 (default: the scene's "
                     "noise.odometry)");
}

sim::OdometryNoiseSpec ParseOdometryNoise(const std::string& text) {
  const std::size_t comma = text.find(',');
  auto sigma = [&](const std::string& part) -> std::optional<double> {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(part, &used);
    } catch (const std::exception&) {
      return std::nullopt;
    }
    if (used != part.size() || !(v >= 0.0 && v <= sim::kMaxOdometrySigma)) return std::nullopt;
    return v;
  };
  const std::optional<double> t =
      comma == std::string::npos ? std::nullopt : sigma(text.substr(0, comma));
  const std::optional<double> r =
      comma == std::string::npos ? std::nullopt : sigma(text.substr(comma + 1));
  if (!t || !r) {
    throw InputError("--odometry-noise: expected T,R, two sigmas in [0, " +
                     std::to_string(static_cast<int>(sim::kMaxOdometrySigma)) +
                     "] such as 0.02,0.02, found '" + text + "'");
  }
  return {*t, *r};
}

sim::Scene LoadSceneWithOverrides(const std::string& file, const SceneOverrides& overrides) {
  std::optional<std::pair<int, int>> size;
  if (overrides.resolution) {
    size = ParseSize(*overrides.resolution, "--resolution");
    if (!sim::IsSupportedResolution(size->first, size->second)) {
      throw InputError("--resolution: expected one of " + sim::SupportedResolutionsText() +
                       " (the sizes a scene file allows), found '" + *overrides.resolution + "'");
    }
  }
  std::optional<std::uint64_t> seed;
  if (overrides.seed) {
    seed = ParseWholeNumber<std::uint64_t>(*overrides.seed);
    if (!seed) {
      throw InputError("--seed: expected a whole number in [0, 2^64 - 1], found '" +
                       *overrides.seed + "'");
    }
  }
  if (overrides.image_sigma &&
      !(*overrides.image_sigma >= 0.0 && *overrides.image_sigma <= sim::kMaxImageSigma)) {
    throw InputError("--noise: expected a number of grey levels in [0, " +
                     std::to_string(static_cast<int>(sim::kMaxImageSigma)) + "], found " +
                     std::to_string(*overrides.image_sigma));
  }
  std::optional<sim::OdometryNoiseSpec> odometry;
  if (overrides.odometry_noise) odometry = ParseOdometryNoise(*overrides.odometry_noise);
  sim::Scene scene = sim::LoadScene(file);
  if (size) {
    scene.camera.width_px = size->first;
    scene.camera.height_px = size->second;
  }
  if (seed) scene.noise.seed = *seed;
  if (overrides.image_sigma) scene.noise.image_sigma = *overrides.image_sigma;
  if (odometry) scene.noise.odometry = *odometry;
  return scene;
}

std::vector<sim::MotionStep> ParseMotionOption(const std::string& script,
                                               const std::string& option) {
  try {
    return sim::ParseMotionScript(script);
  } catch (const sim::MotionScriptError& e) {
    throw InputError(option + ": " + e.what());
  }
}

void AddRenderCommand(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render",
      "Render the camera view and its ground truth, or a before/after pair with exact flow");
  cmd->footer(
      "Renders the scene's camera view from the robot's start pose with ground truth: image.png, "
      "depth_mm.png (16-bit mm), depth_m.tiff (float m), labels.png, labels_color.png, "
      "pose.json. With --motion, render before/ and after/ the motion and write flow_gt.flo "
      "(exact flow before -> after, Middlebury), flow_gt.png, occlusion.png and motion.json.\n"
      "Exit status: 0 success, 2 bad input (nothing is written), 1 internal failure.");
  cmd->add_option("scene", args->scene, "Scene YAML file")->required();
  cmd->add_option("--out", args->out, kOutFolderHelp)->required();
  CLI::Option* motion =
      cmd->add_option("--motion", args->motion,
                      "Motion script between the two frames, e.g. \"rotate -90deg; translate "
                      "0.05; rotate 90deg\" (translate in m, cm or mm; rotate in deg or rad, CCW "
                      "positive)");
  args->overrides.AddOptions(*cmd);
  cmd->callback([args, motion] {
    args->motion_given = motion->count() > 0;
    Render(*args);
  });
}

}  // namespace fbn::robot
