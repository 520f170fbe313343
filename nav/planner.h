#pragma once
/// @file
/// The planner interface shared by the dynamic field planner and its baselines.
///
/// Every planner works on the same conductivity grid: a CV_64FC1 image, column x (right), row y
/// (down), one cell per pixel, values in [0, 1]. A cell whose conductivity is below
/// kBlockedConductivity is an obstacle (it insulates: no current crosses its faces and no path
/// enters it); the others conduct with their value (the RCM of paper section 2.5). Paths are
/// sequences of cells, consecutive cells 8-adjacent, a diagonal step only where both orthogonal
/// neighbours conduct (no corner cutting, as in the Moving AI benchmarks).

#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

namespace fbn::nav {

/// Conductivity below which a cell is an obstacle.
inline constexpr double kBlockedConductivity = 0.5;

/// A grid cell: x the column, y the row (image convention, origin top-left).
struct GridCell {
  int x = 0;
  int y = 0;
  friend bool operator==(const GridCell&, const GridCell&) = default;
};

/// The expected outcomes of planning.
enum class PlanStatus {
  kOk,            ///< a path from start to goal
  kGoalBlocked,   ///< the goal cell is an obstacle
  kStartBlocked,  ///< the start cell is an obstacle
  kNoPath,        ///< start and goal are not joined through conducting cells
  kNotConverged,  ///< the solver or the descent did not reach its goal (iterations, rounding)
  kLocalMinimum,  ///< the descent stopped in a local minimum of a potential (potential field)
};

/// "ok", "goal_blocked", "start_blocked", "no_path", "not_converged", "local_minimum".
std::string_view StatusName(PlanStatus status);

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPath;
  /// The driven path: every cell along the straight segments between turning points, in order,
  /// start first, goal last, consecutive cells 8-adjacent. Empty unless status is kOk.
  std::vector<GridCell> points;
  /// The raw line the planner followed (the field line for the field planners; the cells
  /// visited by the descent for the potential field, also when it fails).
  std::vector<GridCell> field_points;
  /// Where the driven path turns, start and goal included.
  std::vector<GridCell> turning_points;
  /// Octile length of `points` in cells (diagonal steps √2).
  double length_cells = 0.0;
  /// Linear-solver iterations (0 for planners without a solve).
  int solver_iterations = 0;
};

/// Octile length of a cell sequence: √2 per diagonal step, 1 per orthogonal step.
double OctileLength(const std::vector<GridCell>& cells);

/// Whether `cell` lies in the grid and conducts.
bool IsConducting(const cv::Mat& conductivity, GridCell cell);

/// Whether the step a → b (8-adjacent) is allowed: both conduct and, for a diagonal step, both
/// orthogonal neighbours conduct.
bool IsValidStep(const cv::Mat& conductivity, GridCell a, GridCell b);

/// A planner on a conductivity grid. Plan() checks its inputs and dispatches to DoPlan().
class Planner {
 public:
  virtual ~Planner() = default;

  /// Plans from `start` to `goal`. Throws std::invalid_argument when the grid is empty, not
  /// CV_64FC1, holds a value outside [0, 1] or a non-finite one, or when start or goal lie
  /// outside the grid. Blocked start or goal and unreachable goals are typed results.
  PlanResult Plan(const cv::Mat& conductivity, GridCell start, GridCell goal) const;

  /// A short name: "df", "potential", "harmonic", "astar".
  virtual std::string_view name() const = 0;

 protected:
  /// Called with a valid grid, start and goal inside it, both conducting, start != goal.
  virtual PlanResult DoPlan(const cv::Mat& conductivity, GridCell start, GridCell goal) const = 0;
};

/// The cells turning points apart along a path: start, every cell where the step direction
/// changes, goal.
std::vector<GridCell> TurningPointsOf(const std::vector<GridCell>& path);

}  // namespace fbn::nav
