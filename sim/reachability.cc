#include "sim/reachability.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

#include <opencv2/core.hpp>

#include "nav/astar_planner.h"
#include "sim/occupancy_grid.h"

namespace fbn::sim {
namespace {

/// Distance from p to the segment a–b.
double SegmentDistance_m(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  if (length2 == 0.0) return (p - a).norm();
  const double t = std::clamp((p - a).dot(ab) / length2, 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

/// Douglas–Peucker: marks in `keep` the points of [first, last] that stray farther than
/// tolerance_m from the chord (iteratively, so a long path cannot overflow the stack).
void Simplify(const std::vector<Eigen::Vector2d>& points, double tolerance_m,
              std::vector<bool>& keep) {
  std::vector<std::pair<std::size_t, std::size_t>> spans = {{0, points.size() - 1}};
  while (!spans.empty()) {
    const auto [first, last] = spans.back();
    spans.pop_back();
    double worst_m = -1.0;
    std::size_t worst = first;
    for (std::size_t i = first + 1; i < last; ++i) {
      const double d = SegmentDistance_m(points[i], points[first], points[last]);
      if (d > worst_m) {
        worst_m = d;
        worst = i;
      }
    }
    if (worst_m > tolerance_m) {
      keep[worst] = true;
      spans.push_back({first, worst});
      spans.push_back({worst, last});
    }
  }
}

}  // namespace

std::string_view ReachabilityStatusName(ReachabilityStatus status) {
  switch (status) {
    case ReachabilityStatus::kReachable:
      return "reachable";
    case ReachabilityStatus::kStartBlocked:
      return "start blocked";
    case ReachabilityStatus::kGoalBlocked:
      return "goal blocked";
    case ReachabilityStatus::kNoPath:
      return "no path";
  }
  return "?";
}

int GroundTruthPath::turns() const {
  return waypoints_W.size() < 2 ? 0 : static_cast<int>(waypoints_W.size()) - 2;
}

GroundTruthPath FindGroundTruthPath(const Scene& scene, const ReachabilityOptions& options) {
  if (!(std::isfinite(options.resolution_m) && options.resolution_m > 0.0)) {
    throw std::invalid_argument("FindGroundTruthPath: resolution_m must be positive, got " +
                                std::to_string(options.resolution_m));
  }
  if (!(std::isfinite(options.simplify_tolerance_m) && options.simplify_tolerance_m >= 0.0)) {
    throw std::invalid_argument("FindGroundTruthPath: simplify_tolerance_m must be ≥ 0, got " +
                                std::to_string(options.simplify_tolerance_m));
  }
  GroundTruthPath path;
  path.resolution_m = options.resolution_m;
  path.inflate_m = options.inflate_m < 0.0 ? scene.robot.radius_m : options.inflate_m;
  const OccupancyGrid grid = MakeOccupancyGrid(scene, path.resolution_m, path.inflate_m);
  const Eigen::Vector2i start = grid.CellOf({scene.robot.start.x_m, scene.robot.start.y_m});
  const Eigen::Vector2i goal = grid.CellOf(scene.goal_W);
  if (!grid.Contains(start) || grid.IsOccupied(start)) {
    path.status = ReachabilityStatus::kStartBlocked;
    return path;
  }
  if (!grid.Contains(goal) || grid.IsOccupied(goal)) {
    path.status = ReachabilityStatus::kGoalBlocked;
    return path;
  }
  cv::Mat conductivity(grid.occupied.size(), CV_64FC1);
  for (int row = 0; row < conductivity.rows; ++row) {
    const unsigned char* occupied = grid.occupied.ptr<unsigned char>(row);
    double* rho = conductivity.ptr<double>(row);
    for (int col = 0; col < conductivity.cols; ++col) {
      rho[col] = occupied[col] == OccupancyGrid::kFree ? 1.0 : 0.0;
    }
  }
  const nav::PlanResult plan =
      nav::AStarPlanner().Plan(conductivity, {start.x(), start.y()}, {goal.x(), goal.y()});
  if (plan.status != nav::PlanStatus::kOk) {
    path.status = ReachabilityStatus::kNoPath;
    return path;
  }
  path.status = ReachabilityStatus::kReachable;
  path.length_m = plan.length_cells * path.resolution_m;
  std::vector<Eigen::Vector2d> points;
  points.reserve(plan.points.size());
  for (const nav::GridCell& c : plan.points) points.push_back(grid.CellCentre_W(c.x, c.y));
  std::vector<bool> keep(points.size(), false);
  keep.front() = keep.back() = true;
  Simplify(points, options.simplify_tolerance_m, keep);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (keep[i]) path.waypoints_W.push_back(points[i]);
  }
  return path;
}

bool GoalReachable(const Scene& scene, const ReachabilityOptions& options) {
  return FindGroundTruthPath(scene, options).reachable();
}

}  // namespace fbn::sim
