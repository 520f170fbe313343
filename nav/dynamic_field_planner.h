#pragma once
/// @file
/// The field based navigator's planner: dynamic field (dynamic_field.h, eq. 2.5–2.14) from the
/// start (source) to the goal (drain), then path searching (path_search.h, section 2.5.2).

#include "nav/dynamic_field.h"
#include "nav/path_search.h"
#include "nav/planner.h"

namespace fbn::nav {

struct DynamicFieldPlannerOptions {
  DynamicFieldOptions field;
  PathSearchOptions search;
};

/// Keeps the field and its solver's workspace between Plan() calls (scratch, no state that
/// changes results): repeated plans on grids of one size allocate no field buffers. Plan() on
/// one object is therefore not thread-safe; use one planner per thread.
class DynamicFieldPlanner final : public Planner {
 public:
  explicit DynamicFieldPlanner(DynamicFieldPlannerOptions options = {}) : options_(options) {}
  std::string_view name() const override { return "df"; }

 private:
  PlanResult DoPlan(const cv::Mat& conductivity, GridCell start, GridCell goal) const override;
  DynamicFieldPlannerOptions options_;
  mutable DynamicFieldWorkspace workspace_;
  mutable DynamicField field_;
};

}  // namespace fbn::nav
