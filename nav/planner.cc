#include "nav/planner.h"

#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace fbn::nav {

std::string_view StatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kGoalBlocked:
      return "goal_blocked";
    case PlanStatus::kStartBlocked:
      return "start_blocked";
    case PlanStatus::kNoPath:
      return "no_path";
    case PlanStatus::kNotConverged:
      return "not_converged";
    case PlanStatus::kLocalMinimum:
      return "local_minimum";
  }
  return "?";
}

double OctileLength(const std::vector<GridCell>& cells) {
  double length = 0.0;
  for (size_t i = 1; i < cells.size(); ++i) {
    const int dx = std::abs(cells[i].x - cells[i - 1].x);
    const int dy = std::abs(cells[i].y - cells[i - 1].y);
    const int diagonal = std::min(dx, dy);
    length += diagonal * std::sqrt(2.0) + (std::max(dx, dy) - diagonal);
  }
  return length;
}

bool IsConducting(const cv::Mat& conductivity, GridCell cell) {
  return cell.x >= 0 && cell.y >= 0 && cell.x < conductivity.cols && cell.y < conductivity.rows &&
         conductivity.at<double>(cell.y, cell.x) >= kBlockedConductivity;
}

bool IsValidStep(const cv::Mat& conductivity, GridCell a, GridCell b) {
  if (std::abs(a.x - b.x) > 1 || std::abs(a.y - b.y) > 1) return false;
  if (!IsConducting(conductivity, a) || !IsConducting(conductivity, b)) return false;
  if (a.x != b.x && a.y != b.y) {
    return IsConducting(conductivity, {b.x, a.y}) && IsConducting(conductivity, {a.x, b.y});
  }
  return true;
}

PlanResult Planner::Plan(const cv::Mat& conductivity, GridCell start, GridCell goal) const {
  if (conductivity.empty()) throw std::invalid_argument("Plan: the conductivity grid is empty");
  if (conductivity.type() != CV_64FC1) {
    throw std::invalid_argument("Plan: the conductivity grid must be CV_64FC1");
  }
  for (int y = 0; y < conductivity.rows; ++y) {
    for (int x = 0; x < conductivity.cols; ++x) {
      const double rho = conductivity.at<double>(y, x);
      if (!std::isfinite(rho) || rho < 0.0 || rho > 1.0) {
        throw std::invalid_argument("Plan: conductivity " + std::to_string(rho) + " at (" +
                                    std::to_string(x) + ", " + std::to_string(y) +
                                    ") is outside [0, 1]");
      }
    }
  }
  const auto inside = [&](GridCell c) {
    return c.x >= 0 && c.y >= 0 && c.x < conductivity.cols && c.y < conductivity.rows;
  };
  if (!inside(start)) throw std::invalid_argument("Plan: the start lies outside the grid");
  if (!inside(goal)) throw std::invalid_argument("Plan: the goal lies outside the grid");
  PlanResult result;
  if (!IsConducting(conductivity, start)) {
    result.status = PlanStatus::kStartBlocked;
    return result;
  }
  if (!IsConducting(conductivity, goal)) {
    result.status = PlanStatus::kGoalBlocked;
    return result;
  }
  if (start == goal) {
    result.status = PlanStatus::kOk;
    result.points = {start};
    result.field_points = {start};
    result.turning_points = {start};
    return result;
  }
  return DoPlan(conductivity, start, goal);
}

std::vector<GridCell> TurningPointsOf(const std::vector<GridCell>& path) {
  std::vector<GridCell> turns;
  if (path.empty()) return turns;
  turns.push_back(path.front());
  for (size_t i = 1; i + 1 < path.size(); ++i) {
    const int dx0 = path[i].x - path[i - 1].x, dy0 = path[i].y - path[i - 1].y;
    const int dx1 = path[i + 1].x - path[i].x, dy1 = path[i + 1].y - path[i].y;
    if (dx0 != dx1 || dy0 != dy1) turns.push_back(path[i]);
  }
  if (path.size() > 1) turns.push_back(path.back());
  return turns;
}

}  // namespace fbn::nav
