// fbn plan: a planner on a grid map, with the path as JSON and pictures.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <opencv2/imgproc.hpp>

#include "nav/astar_planner.h"
#include "nav/dynamic_field.h"
#include "nav/dynamic_field_planner.h"
#include "nav/grid_map_io.h"
#include "nav/harmonic_planner.h"
#include "nav/potential_field_planner.h"
#include "robot/cli/cli.h"
#include "robot/eval/artifacts.h"
#include "robot/eval/pictures.h"
#include "robot/output/output_dir.h"

namespace fbn::robot {
namespace {

// Pictures are scaled up (nearest neighbour) until their longer side reaches this.
constexpr int kMinPictureSide_px = 512;

struct PlanArgs {
  std::string map;
  std::string start;
  std::string goal;
  std::string planner = "df";
  std::string out;
};

nav::GridCell ParseCell(const std::string& text, const std::string& option) {
  int x = 0, y = 0;
  char comma = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &x, &comma, &y, &extra) != 3 || comma != ',') {
    throw InputError(option + ": expected X,Y (column,row) in cells, found \"" + text + "\"");
  }
  return {x, y};
}

std::unique_ptr<nav::Planner> MakePlanner(const std::string& name) {
  if (name == "df") return std::make_unique<nav::DynamicFieldPlanner>();
  if (name == "potential") return std::make_unique<nav::PotentialFieldPlanner>();
  if (name == "harmonic") return std::make_unique<nav::HarmonicPlanner>();
  if (name == "astar") return std::make_unique<nav::AStarPlanner>();
  throw InputError("--planner: expected df, potential, harmonic or astar, found \"" + name + "\"");
}

nlohmann::json CellsJson(const std::vector<nav::GridCell>& cells) {
  nlohmann::json j = nlohmann::json::array();
  for (const nav::GridCell& c : cells) j.push_back({c.x, c.y});
  return j;
}

int PictureScale(const cv::Mat& grid) {
  const int side = std::max(grid.cols, grid.rows);
  return std::max(1, (kMinPictureSide_px + side - 1) / side);
}

cv::Mat Upscaled(const cv::Mat& image, int scale) {
  cv::Mat big;
  cv::resize(image, big, cv::Size(), scale, scale, cv::INTER_NEAREST);
  return big;
}

cv::Point Centre(nav::GridCell c, int scale) {
  return {c.x * scale + scale / 2, c.y * scale + scale / 2};
}

void DrawCells(cv::Mat& image, const std::vector<nav::GridCell>& cells, int scale,
               const cv::Scalar& colour, int thickness) {
  for (size_t i = 1; i < cells.size(); ++i) {
    cv::line(image, Centre(cells[i - 1], scale), Centre(cells[i], scale), colour, thickness,
             cv::LINE_AA);
  }
}

void Plan(const PlanArgs& args) {
  const nav::GridCell start = ParseCell(args.start, "--start");
  const nav::GridCell goal = ParseCell(args.goal, "--goal");
  const std::unique_ptr<nav::Planner> planner = MakePlanner(args.planner);
  const nav::GridMapLoad load = nav::LoadGridMap(args.map);
  if (!load.conductivity) throw InputError(load.error);
  const cv::Mat& rho = *load.conductivity;
  const auto inside = [&](nav::GridCell c) {
    return c.x >= 0 && c.y >= 0 && c.x < rho.cols && c.y < rho.rows;
  };
  const std::string size = std::to_string(rho.cols) + "x" + std::to_string(rho.rows);
  if (!inside(start))
    throw InputError("--start " + args.start + " lies outside the " + size + " map");
  if (!inside(goal)) throw InputError("--goal " + args.goal + " lies outside the " + size + " map");
  OutputDir out(args.out);

  const auto t0 = std::chrono::steady_clock::now();
  const nav::PlanResult result = planner->Plan(rho, start, goal);
  const double time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  WriteJson(out, "path.json",
            {{"status", std::string(nav::StatusName(result.status))},
             {"planner", std::string(planner->name())},
             {"map", args.map},
             {"width", rho.cols},
             {"height", rho.rows},
             {"start", {start.x, start.y}},
             {"goal", {goal.x, goal.y}},
             {"points", CellsJson(result.points)},
             {"field_points", CellsJson(result.field_points)},
             {"turning_points", CellsJson(result.turning_points)},
             {"length", result.length_cells},
             {"length_unit", "cells, octile (diagonal steps sqrt 2)"},
             {"solver_iterations", result.solver_iterations},
             {"time_ms", time_ms},
             {"convention", "[x, y]: x the column, y the row, origin top-left"}});

  const int scale = PictureScale(rho);
  cv::Mat base;
  cv::cvtColor(nav::ConductivityToImage(rho), base, cv::COLOR_GRAY2BGR);
  const bool ends_ok = nav::IsConducting(rho, start) && nav::IsConducting(rho, goal);
  cv::Mat field = Upscaled(
      ends_ok && args.planner == "df" ? CurrentFieldPicture(rho, start, goal) : base, scale);
  DrawCells(field, result.field_points, scale, cv::Scalar(255, 160, 0), 1);
  WriteImage(out, "field.png", field);

  cv::Mat path = Upscaled(base, scale);
  DrawCells(path, result.field_points, scale, cv::Scalar(255, 160, 0), 1);
  DrawCells(path, result.points, scale, cv::Scalar(0, 0, 220), 2);
  for (const nav::GridCell& c : result.turning_points) {
    cv::circle(path, Centre(c, scale), std::max(2, scale / 2), cv::Scalar(0, 160, 0), cv::FILLED);
  }
  cv::circle(path, Centre(start, scale), std::max(3, scale), cv::Scalar(0, 200, 0), 2);
  cv::drawMarker(path, Centre(goal, scale), cv::Scalar(0, 0, 255), cv::MARKER_CROSS,
                 std::max(8, 3 * scale), 2);
  WriteImage(out, "path.png", path);
  out.Commit();
  std::printf("%s: %s, length %.2f cells, %zu turning points, %.2f ms, into %s\n",
              std::string(planner->name()).c_str(),
              std::string(nav::StatusName(result.status)).c_str(), result.length_cells,
              result.turning_points.size(), time_ms, out.target().c_str());
}

}  // namespace

void AddPlanCommand(CLI::App& app) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* cmd = app.add_subcommand("plan", "Plan a path on a grid map (PNG or Moving AI .map)");
  cmd->footer(
      "MAP is a Moving AI .map ('.', 'G', 'S' passable, the rest blocked) or an 8/16-bit image "
      "whose grey level is the conductivity: white free, black obstacle, below half blocked. "
      "Writes path.json (status ok|no_path|goal_blocked|start_blocked|not_converged|"
      "local_minimum, points, field_points, turning_points, length in octile cells, time_ms), "
      "field.png (df: log |J|; obstacles black) and path.png (field line blue, path red).\n"
      "Exit status: 0 a plan was made (whatever its status), 2 bad input (nothing is written), "
      "1 internal failure.");
  cmd->add_option("map", args->map, "Grid map: .map or image file")->required();
  cmd->add_option("--start", args->start, "Start cell X,Y (column,row)")->required();
  cmd->add_option("--goal", args->goal, "Goal cell X,Y (column,row)")->required();
  cmd->add_option("--planner", args->planner, "df (default), potential, harmonic or astar");
  cmd->add_option("--out", args->out, kOutFolderHelp)->required();
  cmd->callback([args] { Plan(*args); });
}

}  // namespace fbn::robot
