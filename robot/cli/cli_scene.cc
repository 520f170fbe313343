// fbn scene check | grid
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "robot/cli/cli.h"
#include "robot/common/whole_number.h"
#include "robot/eval/artifacts.h"
#include "robot/output/output_dir.h"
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

/// Finest --resolution of fbn scene grid: 1 mm (the robot's radius is then 170 cells; scene
/// geometry is not meant finer).
constexpr double kMinGridResolution_m = 1e-3;
/// Largest grid fbn scene grid makes, checked from the room's size before it is allocated:
/// 2^26 cells (one byte each). Measured: the paper room (7 × 5 m) at 0.7 mm, 10000 × 7143 =
/// 71 M cells, takes 0.30 s and 182 MB resident; at 0.1 mm (3.5 G cells) it took 53 s and
/// 3.4 GB. Grids over nav::kMaxGridCells are refused by fbn plan.
constexpr std::int64_t kMaxOccupancyGridCells = std::int64_t{1} << 26;

/// A number as printf's %g writes it ("0.001", "1e-06").
std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

/// Cells of the grid along a room side, as sim::MakeOccupancyGrid counts them (a side within
/// rounding of a whole number of cells gets no extra one).
double GridCells(double side_m, double resolution_m) {
  constexpr double kWholeCellSlack = 1e-9;
  return std::max(1.0, std::ceil(side_m / resolution_m - kWholeCellSlack));
}

/// Refuses a --resolution that would make the scene's grid too large, naming the finest one
/// that fits.
void CheckGridSize(const sim::Scene& scene, const std::string& file, double resolution_m) {
  const double cols = GridCells(scene.room.size_x_m, resolution_m);
  const double rows = GridCells(scene.room.size_y_m, resolution_m);
  if (cols * rows <= static_cast<double>(kMaxOccupancyGridCells)) return;
  // The finest resolution that fits, with 1 % for the cells rounded up at the room's edges,
  // rounded up to two significant digits.
  constexpr double kEdgeCellsMargin = 1.01;
  const double finest_m = kEdgeCellsMargin * std::sqrt(scene.room.size_x_m * scene.room.size_y_m /
                                                       static_cast<double>(kMaxOccupancyGridCells));
  const double step_m = std::pow(10.0, std::floor(std::log10(finest_m)) - 1.0);
  const double suggested_m = std::ceil(finest_m / step_m) * step_m;
  char text[320];
  std::snprintf(text, sizeof text,
                "--resolution %g: the room of %s (%g x %g m) would be %.0f x %.0f = %.0f cells, "
                "over the limit of %lld cells; use a resolution of at least %.2g m",
                resolution_m, file.c_str(), scene.room.size_x_m, scene.room.size_y_m, cols, rows,
                cols * rows, static_cast<long long>(kMaxOccupancyGridCells), suggested_m);
  throw InputError(text);
}

void WriteGrid(const std::string& file, double resolution_m, double inflate_m,
               const std::string& out) {
  if (!(std::isfinite(resolution_m) && resolution_m >= kMinGridResolution_m)) {
    throw InputError("--resolution " + Number(resolution_m) +
                     ": must be a finite number of metres, at least " +
                     Number(kMinGridResolution_m));
  }
  if (!(std::isfinite(inflate_m) && inflate_m >= 0.0)) {
    throw InputError("--inflate " + Number(inflate_m) +
                     ": must be a finite, non-negative number of metres");
  }
  const std::filesystem::path out_path(out);
  if (out_path.extension() != ".png") throw InputError("--out " + out + ": must end in .png");
  const sim::Scene scene = sim::LoadScene(file);
  CheckGridSize(scene, file, resolution_m);
  OutputFile png(out_path);
  const sim::OccupancyGrid grid = sim::MakeOccupancyGrid(scene, resolution_m, inflate_m);
  png.Commit(EncodeImage(out_path, grid.occupied));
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
  const std::size_t x = text.find_first_of("xX");
  const std::string_view all(text);
  const std::optional<int> w =
      x == std::string::npos ? std::nullopt : ParseWholeNumber<int>(all.substr(0, x));
  const std::optional<int> h =
      x == std::string::npos ? std::nullopt : ParseWholeNumber<int>(all.substr(x + 1));
  if (!w || !h || *w <= 0 || *h <= 0) {
    throw InputError(what + ": expected WIDTHxHEIGHT such as 320x240, found '" + text + "'");
  }
  return {*w, *h};
}

}  // namespace fbn::robot
