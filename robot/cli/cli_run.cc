// fbn run: the FBN cycle on a scene in the simulator, with panels, metrics and a report.
#include <cstdio>
#include <memory>
#include <string>

#include "robot/cli/cli.h"
#include "robot/cli/navigator_choice.h"
#include "robot/eval/scene_run.h"
#include "robot/navigator/navigator.h"
#include "robot/output/output_dir.h"

namespace fbn::robot {

bool PlanOnCheckedObstacles(const std::string& obstacle_map) {
  if (obstacle_map == "checked") return true;
  if (obstacle_map == "basic") return false;
  throw InputError("--obstacle-map: expected checked or basic, found \"" + obstacle_map + "\"");
}

namespace {

struct RunArgs {
  std::string scene;
  std::string out;
  bool quiet = false;
  bool no_panels = false;
  NavigatorChoice navigator;
  SceneOverrides overrides;
};

void Run(const RunArgs& args) {
  SceneRunOptions options;
  options.navigator = args.navigator.Resolve();
  const sim::Scene scene = LoadSceneWithOverrides(args.scene, args.overrides);
  OutputDir out(args.out);
  options.panels = !args.no_panels;
  if (!args.quiet) {
    std::printf("%s: planner %s on the %s map%s, goal (%.2f, %.2f) m, at most %d cycles\n",
                scene.name.c_str(), options.navigator.planner.c_str(),
                options.navigator.plan_on_checked_obstacles ? "checked" : "basic",
                args.navigator.file.empty() ? "" : (", settings " + args.navigator.file).c_str(),
                scene.goal_W.x(), scene.goal_W.y(), scene.expect.max_cycles);
    std::fflush(stdout);
    options.progress = [](const std::string& line) {
      std::printf("  %s\n", line.c_str());
      std::fflush(stdout);
    };
  }
  const nlohmann::json metrics = RunScene(scene, options, out);
  out.Commit();
  if (!args.quiet) {
    std::printf(
        "%s: %s after %d cycles, %.2f m from the goal, %d collisions, %d bumps, "
        "path %.2f m, %.1f s\nReport: %s/report.html\n",
        scene.name.c_str(), metrics["outcome"].get<std::string>().c_str(),
        metrics["cycles"].get<int>(), metrics["final_distance_to_goal_m"].get<double>(),
        metrics["collisions"].get<int>(), metrics["bumps"].get<int>(),
        metrics["path_length_m"].get<double>(), metrics["wall_time_s"].get<double>(),
        out.target().c_str());
  }
}

}  // namespace

void AddRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Run the FBN cycle on a scene in the simulator until the goal or the cycle budget");
  cmd->footer(
      "Each cycle images, moves sideways by the 5 cm baseline, images again, and runs flow, "
      "depth, obstacle map, enlargement, RCM, field and path search, then drives (part of) the "
      "path. Writes metrics.json (outcome, success, collisions, bumps, cycles, path and optimal "
      "length, per-stage times, flow EPE, depth error, obstacle precision/recall per cycle), "
      "report.html, topdown.png and cycles/NN/ with the paper's eight panels (docs/run.md). The "
      "scene's expect block sets the navigator's goal radius and cycle budget; metrics.json "
      "records every setting the navigator used.\n"
      "Exit status: 0 the run finished (whether or not it reached the goal), 2 bad input "
      "(nothing is written), 1 internal failure.");
  cmd->add_option("scene", args->scene, "Scene file (.yaml)")->required();
  cmd->add_option("--out", args->out, kOutFolderHelp)->required();
  cmd->add_flag("--quiet", args->quiet, "Print nothing but errors");
  cmd->add_flag("--no-panels", args->no_panels, "Skip the per-cycle panel pictures");
  args->navigator.AddOptions(*cmd);
  args->overrides.AddOptions(*cmd);
  cmd->callback([args] { Run(*args); });
}

}  // namespace fbn::robot
