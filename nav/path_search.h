#pragma once
/// @file
/// Path searching on the dynamic field (paper section 2.5.2) and the motion commands of a path.
///
/// 1. Field line: from the source, step to the best of the three 8-neighbours in the direction
///    of J (the neighbour nearest J's direction and the two beside it), scored by the dot
///    product of the unit J here and the unit J there (the paper's rule) plus the alignment of
///    the step with J here (which keeps the line on the streamline where J barely changes).
///    Only neighbours of lower potential carrying more than 1e-6 A count (dead ends carry only
///    the solver error), so the line cannot cycle and ends at
///    the drain; a diagonal step needs both orthogonal neighbours conducting (no corner
///    cutting). Where none of the three qualifies, the steepest descent of φ is taken.
/// 2. Segments: points join the current straight segment while their standard deviation from
///    the chord (segment start → newest point) stays below a threshold; past it, the previous
///    point is a turning point and a new segment starts there.
/// 3. Straightening: from each vertex, go straight to the farthest turning point visible by line
///    of sight (every cell of the 8-connected digital segment conducts, no corner cut); where no
///    turning point is visible, to the farthest visible field-line point before the next one.
///    The driven path is every cell of those segments, so it never enters an obstacle cell.

#include <functional>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "nav/dynamic_field.h"
#include "nav/planner.h"

namespace fbn::nav {

struct PathSearchOptions {
  double segment_deviation_cells = 0.5;  ///< standard-deviation threshold of step 2
  double alignment_weight = 1.0;         ///< weight of the step–J alignment in step 1's score
};

struct FieldLine {
  PlanStatus status = PlanStatus::kNoPath;  ///< kOk, or kNotConverged if the line stalls
  std::vector<GridCell> cells;              ///< source first, drain last when kOk
};

/// Step 1 on a solved field (field.status must be kOk).
FieldLine TraceFieldLine(const DynamicField& field, const cv::Mat& conductivity, GridCell source,
                         GridCell drain, const PathSearchOptions& options = {});

/// Step 2: indices into `line` of its turning points, first and last included.
std::vector<size_t> SegmentTurningIndices(const std::vector<GridCell>& line,
                                          double deviation_threshold_cells);

/// The 8-connected digital segment from a to b (Bresenham), both included.
std::vector<GridCell> DigitalSegment(GridCell a, GridCell b);

/// Whether DigitalSegment(a, b) is a valid path: every step IsValidStep.
bool LineOfSightFree(const cv::Mat& conductivity, GridCell a, GridCell b);

struct DrivenPath {
  std::vector<GridCell> points;          ///< every cell, 8-adjacent, start to goal
  std::vector<GridCell> turning_points;  ///< the vertices, start and goal included
};

/// Step 3. `line` must be a valid path (consecutive cells valid steps).
DrivenPath StraightenPath(const cv::Mat& conductivity, const std::vector<GridCell>& line,
                          const std::vector<size_t>& turning_indices);

/// A motion of the synchro-drive robot: rotate in place (rad, CCW positive) or drive straight
/// (m).
struct MotionCommand {
  enum class Kind { kRotate, kTranslate };
  Kind kind = Kind::kTranslate;
  double value = 0.0;  ///< rad for kRotate, m for kTranslate
};

/// Maps a pixel (x column, y row, pixel units) to the floor point in the robot base frame B
/// (x forward, y left, m) — in image use eq. 2.3 through the floor plane; nullopt where the
/// pixel does not see the floor.
using PixelToFloor = std::function<std::optional<Eigen::Vector2d>(const Eigen::Vector2d&)>;

/// Rotate/translate commands that drive through the turning points in order, starting at the
/// first one with heading `initial_heading_rad` (in B, 0 = +x). nullopt if a turning point does
/// not map to the floor. Rotations are wrapped to (−π, π]; zero-length segments are skipped.
std::optional<std::vector<MotionCommand>> TurningPointsToCommands(
    const std::vector<GridCell>& turning_points, const PixelToFloor& pixel_to_floor,
    double initial_heading_rad = 0.0);

}  // namespace fbn::nav
