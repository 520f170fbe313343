#include "nav/potential_field_planner.h"

#include <opencv2/imgproc.hpp>

namespace fbn::nav {
namespace {

constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

}  // namespace

PlanResult PotentialFieldPlanner::DoPlan(const cv::Mat& conductivity, GridCell start,
                                         GridCell goal) const {
  // Distance to the nearest obstacle with the border as an obstacle ring.
  cv::Mat free_padded = cv::Mat::zeros(conductivity.rows + 2, conductivity.cols + 2, CV_8UC1);
  for (int y = 0; y < conductivity.rows; ++y) {
    for (int x = 0; x < conductivity.cols; ++x) {
      if (IsConducting(conductivity, {x, y})) free_padded.at<std::uint8_t>(y + 1, x + 1) = 1;
    }
  }
  cv::Mat distance;
  cv::distanceTransform(free_padded, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  const auto potential = [&](GridCell c) {
    const double dx = c.x - goal.x, dy = c.y - goal.y;
    double u = 0.5 * options_.attractive_gain * (dx * dx + dy * dy);
    const double d = distance.at<float>(c.y + 1, c.x + 1);
    if (d <= options_.influence_distance_cells) {
      const double r = 1.0 / d - 1.0 / options_.influence_distance_cells;
      u += 0.5 * options_.repulsive_gain * r * r;
    }
    return u;
  };
  PlanResult result;
  GridCell c = start;
  result.field_points.push_back(c);
  while (!(c == goal)) {
    GridCell best = c;
    double best_u = potential(c);
    for (int k = 0; k < 8; ++k) {
      const GridCell nb{c.x + kDx[k], c.y + kDy[k]};
      if (!IsValidStep(conductivity, c, nb)) continue;
      const double u = nb == goal ? -1.0 : potential(nb);
      if (u < best_u) {
        best_u = u;
        best = nb;
      }
    }
    if (best == c) {
      result.status = PlanStatus::kLocalMinimum;
      return result;
    }
    c = best;
    result.field_points.push_back(c);
  }
  result.points = result.field_points;
  result.turning_points = TurningPointsOf(result.points);
  result.length_cells = OctileLength(result.points);
  result.status = PlanStatus::kOk;
  return result;
}

}  // namespace fbn::nav
