#pragma once
/// @file
/// The floor memory: a top-down grid over the floor in the odometry frame W that accumulates
/// what each cycle's perception said about the floor — free, obstacle, or nothing (unknown) —
/// and what the bump switches and the robot's own swept disc proved.
///
/// Each cell holds an evidence score: an obstacle observation adds obstacle_gain, a free one
/// subtracts free_gain, clamped to [−max_score, max_score]; a cell is an obstacle while its
/// score is at least obstacle_score, free while it is negative, unknown otherwise (never
/// observed, evidence that cancels, or an obstacle seen too few times). Several observations of one
/// cell within one cycle count once (Observe takes a cycle's whole verdict), an obstacle verdict
/// winning over a free one. A bump sets its cell to max_score; a drive without a bump sets the
/// cells under the robot's disc to −max_score.
///
/// The grid is square, extent_m wide, centred on W's origin (the odometry's start); points
/// outside it are ignored. For planning, ConductivityWindow cuts the part of the grid that
/// holds two points and every observed cell, with a margin of unknown floor around it, and
/// turns it into a planner grid (nav/planner.h): obstacle cells grown by a clearance radius
/// insulate, free cells conduct fully, unknown cells conduct with a lower value.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "nav/planner.h"

namespace fbn::robot {

struct FloorMemoryOptions {
  /// Side of a cell, metres.
  double cell_m = 0.04;
  /// Side of the square grid centred on W's origin, metres.
  double extent_m = 24.0;
  /// Score added per cycle that saw an obstacle in the cell ...
  int obstacle_gain = 2;
  /// ... and subtracted per cycle that saw free floor there: an obstacle's base seen from two
  /// views outweighs the free floor in front of it that a third view's contact, a few
  /// centimetres off, lets into its cell.
  int free_gain = 1;
  /// A cell is an obstacle from this score on: an obstacle seen in one view only (a speck of
  /// the obstacle map's noise, grown by the robot's size, would close whole passages) is not.
  int obstacle_score = 3;
  /// Scores are clamped to [−max_score, max_score].
  int max_score = 6;

  /// Calls visit(key, field) for every field of `self` (an options object, const or not) in
  /// declaration order, the key being the field's name: the settings file's keys
  /// (robot/navigator/navigator_settings.h).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("cell_m", self.cell_m);
    visit("extent_m", self.extent_m);
    visit("obstacle_gain", self.obstacle_gain);
    visit("free_gain", self.free_gain);
    visit("obstacle_score", self.obstacle_score);
    visit("max_score", self.max_score);
  }

  /// Every invalid field with its value, one per line; empty when usable.
  std::string Problems() const;
};

enum class FloorCellState : std::uint8_t { kUnknown, kFree, kObstacle };

/// A cell of the memory's grid: column x along W's +x, row y along W's +y.
struct FloorCell {
  int x = 0;
  int y = 0;
  friend bool operator==(const FloorCell&, const FloorCell&) = default;
};

/// A rectangle of the memory as a planner grid (nav/planner.h): grid cell (x, y) is memory cell
/// (origin.x + x, origin.y + y).
struct FloorWindow {
  cv::Mat conductivity;  ///< CV_64FC1
  FloorCell origin;      ///< the memory cell of grid cell (0, 0)
  double cell_m = 0.0;
  double half_extent_m = 0.0;  ///< the memory's half extent (cell index 0 starts there)

  /// The grid cell holding p_W (maybe outside the grid).
  nav::GridCell CellOf(const Eigen::Vector2d& p_W) const;
  /// The centre of a grid cell, W.
  Eigen::Vector2d CentreOf(nav::GridCell cell) const;
  bool Contains(nav::GridCell cell) const;
};

class FloorMemory {
 public:
  /// Throws std::invalid_argument unless options.Problems() is empty.
  explicit FloorMemory(const FloorMemoryOptions& options = {});

  /// One cycle's verdict: floor points (W) seen free and floor points seen occupied by an
  /// obstacle. Each cell counts once; a cell in both lists counts as an obstacle.
  void Observe(const std::vector<Eigen::Vector2d>& free_W,
               const std::vector<Eigen::Vector2d>& obstacle_W);
  /// A bump switch closed at contact_W: its cell is an obstacle with the strongest evidence.
  void MarkBump(const Eigen::Vector2d& contact_W);
  /// The robot's disc (radius_m) moved from a_W to b_W without a bump: every cell whose centre it
  /// covered is free with the strongest evidence.
  void MarkSwept(const Eigen::Vector2d& a_W, const Eigen::Vector2d& b_W, double radius_m);

  FloorCellState State(const Eigen::Vector2d& p_W) const;
  /// Cells ever observed (any score change), for the window's extent.
  bool Empty() const { return !observed_; }

  /// The memory as a planner grid over the rectangle holding a_W, b_W and every observed cell,
  /// grown by margin_m: cells whose centre lies within clearance_m of an obstacle cell's
  /// centre insulate (0), other free cells conduct 1, unknown cells unknown_conductivity
  /// (which must lie in [kBlockedConductivity, 1]).
  FloorWindow ConductivityWindow(const Eigen::Vector2d& a_W, const Eigen::Vector2d& b_W,
                                 double margin_m, double clearance_m,
                                 double unknown_conductivity) const;

  /// A copy in which every obstacle cell whose centre `keep` rejects is unknown (score 0), for
  /// judging which evidence a verdict rests on. `keep` is asked once for each obstacle cell, in
  /// row-major order.
  FloorMemory KeepingObstacles(const std::function<bool(const Eigen::Vector2d&)>& keep) const;

  /// The whole grid's states, CV_8UC1 (FloorCellState values), row y along W's +y.
  const cv::Mat& states() const { return state_; }
  const FloorMemoryOptions& options() const { return options_; }
  /// The memory cell holding p_W; nullopt outside the grid.
  std::optional<FloorCell> CellOf(const Eigen::Vector2d& p_W) const;
  /// The centre of a memory cell, W.
  Eigen::Vector2d CentreOf(FloorCell cell) const;

 private:
  void Touch(FloorCell cell);
  void SetScore(FloorCell cell, int score);

  FloorMemoryOptions options_;
  int size_ = 0;
  cv::Mat score_;  ///< CV_32SC1
  cv::Mat state_;  ///< CV_8UC1, FloorCellState of score_
  bool observed_ = false;
  FloorCell min_seen_{0, 0}, max_seen_{0, 0};  ///< bounding box of observed cells
};

/// A memory's planner grid for a clearance (FloorMemory::ConductivityWindow with margin_m and
/// unknown_conductivity), with a_W's cell moved to the nearest conducting cell within the
/// clearance plus a cell (the robot may stand within the clearance of a remembered obstacle:
/// drives end on enlarged edges) and b_W's within b_radius_m (the goal may lie beside one);
/// nullopt for either when there is none.
struct MemoryGrid {
  FloorWindow window;
  std::optional<nav::GridCell> start, goal;
};
MemoryGrid MemoryGridBetween(const FloorMemory& memory, const Eigen::Vector2d& a_W,
                             const Eigen::Vector2d& b_W, double clearance_m, double margin_m,
                             double unknown_conductivity, double b_radius_m);

/// What a memory says of the way from a_W to b_W: kEnclosed when MemoryGridBetween, with the
/// obstacles grown by clearance_m, has no way between the two cells even through unknown floor;
/// kWay when it has one; kNoJudgement when either has no conducting cell.
enum class MemoryVerdict { kWay, kEnclosed, kNoJudgement };
MemoryVerdict JudgeEnclosure(const FloorMemory& memory, const Eigen::Vector2d& a_W,
                             const Eigen::Vector2d& b_W, double clearance_m, double margin_m,
                             double unknown_conductivity, double b_radius_m);

/// Visits the conducting cells of `grid` 8-connected to `start` (no corner cutting, as
/// nav/planner.h's paths), breadth first, `start` first, until `visit` returns false; visits
/// nothing when `start` does not conduct.
void ForEachReachable(const cv::Mat& grid, nav::GridCell start,
                      const std::function<bool(nav::GridCell)>& visit);

/// Whether `goal` can be reached from `start` through conducting cells of `grid` (8-connected,
/// no corner cutting, as nav/planner.h's paths); false when either does not conduct.
bool Connected(const cv::Mat& grid, nav::GridCell start, nav::GridCell goal);

/// Squared distance of q from the segment a–b (any one length unit, squared).
double SegmentDistance2(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                        const Eigen::Vector2d& q);

/// The conducting cell of `grid` nearest `cell` (squared cell distance, ties by scan order)
/// within max_cells; nullopt when there is none.
std::optional<nav::GridCell> NearestConducting(const cv::Mat& grid, nav::GridCell cell,
                                               int max_cells);

}  // namespace fbn::robot
