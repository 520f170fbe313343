#pragma once
/// @file
/// The classic artificial potential field (Khatib 1986) as a baseline: on every cell
///
///     U = ½·k_att·‖p − p_goal‖² + ½·η·(1/d − 1/d₀)²   (repulsive term only where d ≤ d₀)
///
/// with d the Euclidean distance in cells from the cell centre to the nearest obstacle cell or
/// the grid border, and discrete gradient descent: step to the valid 8-neighbour of lowest U
/// while it is lower than here. A cell with no lower neighbour other than the goal is a local
/// minimum: the planner reports kLocalMinimum, the expected failure on U-shapes and pockets.

#include "nav/planner.h"

namespace fbn::nav {

struct PotentialFieldOptions {
  double attractive_gain = 1.0;           ///< k_att, per cell²
  double repulsive_gain = 1000.0;         ///< η, cells²
  double influence_distance_cells = 3.0;  ///< d₀
};

class PotentialFieldPlanner final : public Planner {
 public:
  explicit PotentialFieldPlanner(PotentialFieldOptions options = {}) : options_(options) {}
  std::string_view name() const override { return "potential"; }

 private:
  PlanResult DoPlan(const cv::Mat& conductivity, GridCell start, GridCell goal) const override;
  PotentialFieldOptions options_;
};

}  // namespace fbn::nav
