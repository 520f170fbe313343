#include "nav/dynamic_field_planner.h"

namespace fbn::nav {

PlanResult DynamicFieldPlanner::DoPlan(const cv::Mat& conductivity, GridCell start,
                                       GridCell goal) const {
  PlanResult result;
  SolveDynamicField(conductivity, start, goal, options_.field, workspace_, field_);
  const DynamicField& field = field_;
  result.solver_iterations = field.iterations;
  if (field.status != PlanStatus::kOk) {
    result.status = field.status;
    return result;
  }
  FieldLine line = TraceFieldLine(field, conductivity, start, goal, options_.search);
  result.field_points = std::move(line.cells);
  if (line.status != PlanStatus::kOk) {
    result.status = line.status;
    return result;
  }
  const std::vector<size_t> turns =
      SegmentTurningIndices(result.field_points, options_.search.segment_deviation_cells);
  DrivenPath driven = TightenPath(
      conductivity, StraightenPath(conductivity, result.field_points, turns).turning_points);
  result.points = std::move(driven.points);
  result.turning_points = std::move(driven.turning_points);
  result.length_cells = OctileLength(result.points);
  result.status = PlanStatus::kOk;
  return result;
}

}  // namespace fbn::nav
