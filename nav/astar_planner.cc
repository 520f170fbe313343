#include "nav/astar_planner.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <queue>
#include <vector>

namespace fbn::nav {
namespace {

constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

double Octile(GridCell a, GridCell b) {
  const int dx = std::abs(a.x - b.x), dy = std::abs(a.y - b.y);
  return std::max(dx, dy) + (std::sqrt(2.0) - 1.0) * std::min(dx, dy);
}

}  // namespace

PlanResult AStarPlanner::DoPlan(const cv::Mat& conductivity, GridCell start, GridCell goal) const {
  const int w = conductivity.cols;
  const size_t n = conductivity.total();
  std::vector<double> g(n, std::numeric_limits<double>::infinity());
  std::vector<int> parent(n, -1);
  std::vector<std::uint8_t> closed(n, 0);
  using Entry = std::pair<double, int>;  // f, index
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const int s = start.y * w + start.x, t = goal.y * w + goal.x;
  g[s] = 0.0;
  open.push({Octile(start, goal), s});
  PlanResult result;
  while (!open.empty()) {
    const int i = open.top().second;
    open.pop();
    if (closed[i]) continue;
    closed[i] = 1;
    if (i == t) break;
    const GridCell c{i % w, i / w};
    for (int k = 0; k < 8; ++k) {
      const GridCell nb{c.x + kDx[k], c.y + kDy[k]};
      if (!IsValidStep(conductivity, c, nb)) continue;
      const int j = nb.y * w + nb.x;
      const double cost = g[i] + (k < 4 ? 1.0 : std::sqrt(2.0));
      if (cost < g[j]) {
        g[j] = cost;
        parent[j] = i;
        open.push({cost + Octile(nb, goal), j});
      }
    }
  }
  if (!closed[t]) {
    result.status = PlanStatus::kNoPath;
    return result;
  }
  for (int i = t; i >= 0; i = parent[i]) result.points.push_back({i % w, i / w});
  std::reverse(result.points.begin(), result.points.end());
  result.field_points = result.points;
  result.turning_points = TurningPointsOf(result.points);
  result.length_cells = OctileLength(result.points);
  result.status = PlanStatus::kOk;
  return result;
}

}  // namespace fbn::nav
