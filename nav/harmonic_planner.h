#pragma once
/// @file
/// The harmonic (Laplace) potential planner (Connolly, Burns, Weiss 1990) done well.
///
/// ∇²u = 0 on the free cells 4-connected to the goal, Dirichlet u = 1 at the goal and u = 0 on
/// obstacle cells and beyond the grid border (a face to either couples to the Dirichlet value).
/// This is u = 1 − φ of the usual form (walls 1, goal 0): solved for u directly, the values near
/// the walls far from the goal are small numbers with full relative precision instead of
/// differences from 1 lost to rounding. Five-point stencil, one SPD solve by multigrid PCG
/// (grid_laplacian_solver.h). The path ascends u (the valid 8-neighbour of highest u, strictly
/// higher) and is straightened as the dynamic field's is (path_search.h). Where u is flat to
/// the solver's precision (very long corridors: u decays geometrically along them) the ascent
/// stalls: kNotConverged.

#include "nav/planner.h"

namespace fbn::nav {

struct HarmonicPlannerOptions {
  double relative_tolerance = 1e-14;
  int max_iterations = 1000;
};

class HarmonicPlanner final : public Planner {
 public:
  explicit HarmonicPlanner(HarmonicPlannerOptions options = {}) : options_(options) {}
  std::string_view name() const override { return "harmonic"; }

 private:
  PlanResult DoPlan(const cv::Mat& conductivity, GridCell start, GridCell goal) const override;
  HarmonicPlannerOptions options_;
};

}  // namespace fbn::nav
