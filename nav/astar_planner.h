#pragma once
/// @file
/// The optimal reference: A* on the 8-connected grid, orthogonal steps cost 1, diagonal √2, a
/// diagonal step only where both orthogonal neighbours conduct (no corner cutting), octile
/// heuristic (admissible and consistent, so the first expansion of the goal is optimal). This
/// is the metric of the Moving AI benchmark optima.

#include "nav/planner.h"

namespace fbn::nav {

class AStarPlanner final : public Planner {
 public:
  std::string_view name() const override { return "astar"; }

 private:
  PlanResult DoPlan(const cv::Mat& conductivity, GridCell start, GridCell goal) const override;
};

}  // namespace fbn::nav
