// fbn scene check | grid
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "robot/cli.h"
#include "robot/output_dir.h"
#include "sim/occupancy_grid.h"
#include "sim/scene.h"

namespace fbn::robot {
namespace {

void CheckScenes(const std::vector<std::string>& files) {
  std::vector<std::string> failures;
  for (const std::string& file : files) {
    try {
      const sim::Scene scene = sim::LoadScene(file);
      std::printf("%s: ok (scene '%s', %zu obstacles, room %.2f x %.2f m)\n", file.c_str(),
                  scene.name.c_str(), scene.obstacles.size(), scene.room.size_x_m,
                  scene.room.size_y_m);
    } catch (const sim::SceneError& e) {
      failures.push_back(e.what());
    }
  }
  if (!failures.empty()) {
    std::string all;
    for (const auto& f : failures) all += (all.empty() ? "" : "\n") + f;
    throw InputError(std::to_string(failures.size()) + " of " + std::to_string(files.size()) +
                     " scene file(s) invalid:\n" + all);
  }
}

void WriteGrid(const std::string& file, double resolution_m, double inflate_m,
               const std::string& out) {
  if (!(resolution_m > 0.0)) throw InputError("--resolution must be positive metres");
  if (!(inflate_m >= 0.0)) throw InputError("--inflate must be non-negative metres");
  const std::filesystem::path out_path(out);
  if (out_path.extension() != ".png") throw InputError("--out " + out + ": must end in .png");
  const sim::Scene scene = sim::LoadScene(file);
  const sim::OccupancyGrid grid = sim::MakeOccupancyGrid(scene, resolution_m, inflate_m);
  OutputDir dir(out_path.parent_path().empty() ? "." : out_path.parent_path());
  if (!cv::imwrite(dir.File(out_path.filename()).string(), grid.occupied)) {
    throw std::runtime_error(out + ": PNG write failed");
  }
  dir.Commit();
  std::printf("%s: %d x %d cells at %.3f m (255 = occupied), inflated by %.3f m\n", out.c_str(),
              grid.occupied.cols, grid.occupied.rows, resolution_m, inflate_m);
}

}  // namespace

void AddSceneCommand(CLI::App& app) {
  CLI::App* scene =
      app.add_subcommand("scene", "Scene files: validate them, make ground-truth maps");
  scene->require_subcommand(1);

  auto files = std::make_shared<std::vector<std::string>>();
  CLI::App* check = scene->add_subcommand("check", "Validate scene files");
  check->footer(
      "Prints 'FILE: ok' for each good one; for bad ones every problem "
      "as FILE:LINE:COLUMN: KEY: expected ..., found ...; exits 2 if any is bad.");
  check->add_option("files", *files, "Scene YAML files")->required();
  check->callback([files] { CheckScenes(*files); });

  struct GridArgs {
    std::string file;
    double resolution_m = 0.02;
    double inflate_m = 0.0;
    std::string out;
  };
  auto grid_args = std::make_shared<GridArgs>();
  CLI::App* grid = scene->add_subcommand("grid",
                                         "Write the scene's top-down occupancy grid as a PNG (255 "
                                         "occupied, 0 free; +x right, +y up).");
  grid->add_option("scene", grid_args->file, "Scene YAML file")->required();
  grid->add_option("--resolution", grid_args->resolution_m, "Cell size in metres")
      ->capture_default_str();
  grid->add_option("--inflate", grid_args->inflate_m,
                   "Grow obstacles by this many metres (the robot radius 0.17 gives the "
                   "configuration space)")
      ->capture_default_str();
  grid->add_option("--out", grid_args->out, "Output PNG file")->required();
  grid->callback([grid_args] {
    WriteGrid(grid_args->file, grid_args->resolution_m, grid_args->inflate_m, grid_args->out);
  });
}

std::pair<int, int> ParseSize(const std::string& text, const std::string& what) {
  int w = 0;
  int h = 0;
  char x = 0;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') ||
      w <= 0 || h <= 0) {
    throw InputError(what + ": expected WIDTHxHEIGHT such as 320x240, found '" + text + "'");
  }
  return {w, h};
}

}  // namespace fbn::robot
