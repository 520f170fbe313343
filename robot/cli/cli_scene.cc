// fbn scene check | grid | generate
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "robot/cli/cli.h"
#include "robot/common/whole_number.h"
#include "robot/eval/artifacts.h"
#include "robot/output/output_dir.h"
#include "sim/occupancy_grid.h"
#include "sim/reachability.h"
#include "sim/scene.h"
#include "sim/scene_generator.h"

namespace fbn::robot {
namespace {

/// "goal reachable on the ground truth, shortest path 5.12 m" or "goal unreachable on the ground
/// truth (no path)", for the lines of check and generate.
std::string TruthText(const sim::GroundTruthPath& truth) {
  char text[128];
  if (truth.reachable()) {
    std::snprintf(text, sizeof text, "goal reachable on the ground truth, shortest path %.2f m",
                  truth.length_m);
  } else {
    std::snprintf(text, sizeof text, "goal unreachable on the ground truth (%s)",
                  std::string(sim::ReachabilityStatusName(truth.status)).c_str());
  }
  return text;
}

/// The disagreement of expect.goal_reachable with the ground truth, or "" when they agree.
std::string ReachabilityProblem(const std::string& file, const sim::Scene& scene,
                                const sim::GroundTruthPath& truth) {
  if (truth.reachable() == scene.expect.goal_reachable) return "";
  char how[160];
  std::snprintf(how, sizeof how, "robot radius %g m, grid %g m", truth.inflate_m,
                truth.resolution_m);
  if (scene.expect.goal_reachable) {
    return file + ": expect.goal_reachable is true but the goal is unreachable on the ground " +
           "truth (" + std::string(sim::ReachabilityStatusName(truth.status)) + "; A* on the " +
           "occupancy grid grown by the robot's radius: " + how + ")";
  }
  char length[64];
  std::snprintf(length, sizeof length, "shortest path %.2f m", truth.length_m);
  return file + ": expect.goal_reachable is false but the goal is reachable on the ground truth (" +
         length + "; A* on the occupancy grid grown by the robot's radius: " + how + ")";
}

void CheckScenes(const std::vector<std::string>& files, bool reachability) {
  std::vector<std::string> failures;
  for (const std::string& file : files) {
    try {
      const sim::Scene scene = sim::LoadScene(file);
      std::string truth_text;
      if (reachability) {
        const sim::GroundTruthPath truth = sim::FindGroundTruthPath(scene);
        if (std::string problem = ReachabilityProblem(file, scene, truth); !problem.empty()) {
          failures.push_back(std::move(problem));
          continue;
        }
        truth_text = "; " + TruthText(truth);
      }
      std::printf("%s: ok (scene '%s', %zu obstacles, room %.2f x %.2f m%s)\n", file.c_str(),
                  scene.name.c_str(), scene.obstacles.size(), scene.room.size_x_m,
                  scene.room.size_y_m, truth_text.c_str());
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

/// The most scenes one fbn scene generate writes (names carry four index digits).
constexpr int kMaxGenerateCount = sim::kMaxSceneIndex + 1;

/// The kinds of --kind: "all" or a comma-separated list of kind names (and "all").
std::vector<sim::SceneKind> ParseKinds(const std::string& text) {
  std::vector<sim::SceneKind> kinds;
  std::vector<std::string> unknown;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t comma = text.find(',', begin);
    const std::string name =
        text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    if (name == "all") {
      kinds.insert(kinds.end(), std::begin(sim::kAllSceneKinds), std::end(sim::kAllSceneKinds));
    } else if (const std::optional<sim::SceneKind> kind = sim::SceneKindFromName(name)) {
      kinds.push_back(*kind);
    } else {
      unknown.push_back("'" + name + "'");
    }
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  if (!unknown.empty()) {
    std::string list;
    for (const std::string& u : unknown) list += (list.empty() ? "" : ", ") + u;
    throw InputError("--kind " + text + ": unknown kind " + list +
                     "; known kinds: " + sim::SceneKindNames() + ", or all");
  }
  return kinds;
}

struct GenerateArgs {
  std::string kind = "all";
  std::string seed = "1";
  std::optional<int> count;
  std::string out;
};

void GenerateScenes(const GenerateArgs& args) {
  const std::vector<sim::SceneKind> kinds = ParseKinds(args.kind);
  const std::optional<std::uint64_t> seed = ParseWholeNumber<std::uint64_t>(args.seed);
  if (!seed) {
    throw InputError("--seed " + args.seed + ": expected a whole number in [0, 2^64 - 1]");
  }
  const int count = args.count.value_or(static_cast<int>(kinds.size()));
  if (count < 1 || count > kMaxGenerateCount) {
    throw InputError("--count " + std::to_string(count) + ": expected a whole number in [1, " +
                     std::to_string(kMaxGenerateCount) + "]");
  }
  OutputDir out(args.out);
  std::vector<int> per_kind(std::size(sim::kAllSceneKinds), 0);
  int reachable = 0;
  for (int index = 0; index < count; ++index) {
    const sim::SceneKind kind = kinds[static_cast<std::size_t>(index) % kinds.size()];
    const sim::GeneratedScene scene = sim::GenerateScene(kind, *seed, index);
    const std::string file = scene.name + ".yaml";
    out.Write(file, scene.yaml);
    ++per_kind[static_cast<std::size_t>(kind)];
    if (scene.truth.reachable()) ++reachable;
    std::printf("%s: %s, %zu obstacles, room %.2f x %.2f m, %s, max_cycles %d\n",
                (std::filesystem::path(args.out) / file).string().c_str(),
                std::string(sim::SceneKindName(kind)).c_str(), scene.scene.obstacles.size(),
                scene.scene.room.size_x_m, scene.scene.room.size_y_m,
                TruthText(scene.truth).c_str(), scene.scene.expect.max_cycles);
  }
  out.Commit();
  std::string summary;
  for (const sim::SceneKind kind : sim::kAllSceneKinds) {
    const int n = per_kind[static_cast<std::size_t>(kind)];
    if (n == 0) continue;
    summary += (summary.empty() ? "" : ", ") + std::string(sim::SceneKindName(kind)) + " " +
               std::to_string(n);
  }
  std::printf("%s: %d scenes (%s); goal reachable in %d, unreachable in %d\n", args.out.c_str(),
              count, summary.c_str(), reachable, count - reachable);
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
  CLI::App* scene = app.add_subcommand(
      "scene", "Scene files: validate them, make ground-truth maps, generate them");
  scene->require_subcommand(1);

  struct CheckArgs {
    std::vector<std::string> files;
    bool no_reachability = false;
  };
  auto check_args = std::make_shared<CheckArgs>();
  CLI::App* check = scene->add_subcommand("check", "Validate scene files");
  check->footer(
      "Prints 'FILE: ok' for each good one; for bad ones every problem "
      "as FILE:LINE:COLUMN: KEY: expected ..., found ...; exits 2 if any is bad. Also "
      "checks expect.goal_reachable against A* on the occupancy grid grown by the robot's "
      "radius (0.02 m cells), unless --no-reachability.");
  check->add_option("files", check_args->files, "Scene YAML files")->required();
  check->add_flag("--no-reachability", check_args->no_reachability,
                  "Skip the ground-truth test of expect.goal_reachable");
  check->callback([check_args] { CheckScenes(check_args->files, !check_args->no_reachability); });

  auto generate_args = std::make_shared<GenerateArgs>();
  CLI::App* generate = scene->add_subcommand(
      "generate",
      "Write generated scene files (docs/scene-format.md, \"Generated scenes\"), each verified "
      "against the ground truth");
  generate->footer(
      "Scene i is of the i-th kind of --kind, cycling, and is named "
      "KIND_SEED_IIII.yaml; it depends on its kind, the seed and i alone, so the "
      "same arguments write the same bytes. Known kinds: " +
      sim::SceneKindNames() + ".");
  generate
      ->add_option("--kind", generate_args->kind,
                   "all, or a comma-separated list of kinds: " + sim::SceneKindNames())
      ->capture_default_str();
  generate->add_option("--seed", generate_args->seed, "Seed, a whole number in [0, 2^64 - 1]")
      ->capture_default_str();
  generate->add_option("--count", generate_args->count,
                       "Number of scenes, 1 to " + std::to_string(kMaxGenerateCount) +
                           " (default: one of each kind of --kind)");
  generate->add_option("--out", generate_args->out, kOutFolderHelp)->required();
  generate->callback([generate_args] { GenerateScenes(*generate_args); });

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
