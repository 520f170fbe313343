#include "nav/harmonic_planner.h"

#include <deque>
#include <vector>

#include "nav/grid_laplacian_solver.h"
#include "nav/path_search.h"

namespace fbn::nav {
namespace {

constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
constexpr double kGoalValue = 1.0;
constexpr double kFaceWeight = 1.0;
// Straightening uses the dynamic field's segmentation threshold.
constexpr double kSegmentDeviationCells = PathSearchOptions{}.segment_deviation_cells;

}  // namespace

PlanResult HarmonicPlanner::DoPlan(const cv::Mat& conductivity, GridCell start,
                                   GridCell goal) const {
  const int w = conductivity.cols, h = conductivity.rows;
  GridLaplacian a(w, h);
  // The goal's conducting region.
  std::deque<GridCell> queue{goal};
  a.active[goal.y * w + goal.x] = 1;
  while (!queue.empty()) {
    const GridCell c = queue.front();
    queue.pop_front();
    for (int k = 0; k < 4; ++k) {
      const GridCell nb{c.x + kDx[k], c.y + kDy[k]};
      if (IsConducting(conductivity, nb) && !a.active[nb.y * w + nb.x]) {
        a.active[nb.y * w + nb.x] = 1;
        queue.push_back(nb);
      }
    }
  }
  PlanResult result;
  if (!a.active[start.y * w + start.x]) {
    result.status = PlanStatus::kNoPath;
    return result;
  }
  const int g = goal.y * w + goal.x;
  a.active[g] = 0;
  std::vector<double> b(a.active.size(), 0.0), u;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (!a.active[i]) continue;
      for (int k = 0; k < 4; ++k) {
        const GridCell nb{x + kDx[k], y + kDy[k]};
        const bool inside = nb.x >= 0 && nb.y >= 0 && nb.x < w && nb.y < h;
        const int j = nb.y * w + nb.x;
        if (inside && a.active[j]) continue;
        a.diagonal_extra[i] += kFaceWeight;  // Dirichlet: wall 0 or goal 1
        if (inside && j == g) b[i] += kFaceWeight * kGoalValue;
      }
      if (x + 1 < w && a.active[i + 1]) a.weight_x[i] = kFaceWeight;
      if (y + 1 < h && a.active[i + w]) a.weight_y[i] = kFaceWeight;
    }
  }
  GridSolverOptions solver;
  solver.relative_tolerance = options_.relative_tolerance;
  solver.max_iterations = options_.max_iterations;
  const GridSolveResult solved = SolveGridLaplacian(a, b, u, solver);
  result.solver_iterations = solved.iterations;
  u[g] = kGoalValue;

  GridCell c = start;
  result.field_points.push_back(c);
  while (!(c == goal)) {
    GridCell best = c;
    double best_u = u[c.y * w + c.x];
    for (int k = 0; k < 8; ++k) {
      const GridCell nb{c.x + kDx[k], c.y + kDy[k]};
      if (!IsValidStep(conductivity, c, nb)) continue;
      const double v = u[nb.y * w + nb.x];
      if (v > best_u) {
        best_u = v;
        best = nb;
      }
    }
    if (best == c) {
      result.status = PlanStatus::kNotConverged;
      return result;
    }
    c = best;
    result.field_points.push_back(c);
  }
  DrivenPath driven =
      StraightenPath(conductivity, result.field_points,
                     SegmentTurningIndices(result.field_points, kSegmentDeviationCells));
  result.points = std::move(driven.points);
  result.turning_points = std::move(driven.turning_points);
  result.length_cells = OctileLength(result.points);
  result.status = PlanStatus::kOk;
  return result;
}

}  // namespace fbn::nav
