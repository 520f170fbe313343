#include "robot/navigator/navigator.h"
#include "robot/navigator/navigator_impl.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <unordered_set>
#include <utility>

#include "nav/astar_planner.h"
#include "nav/bump_switches.h"
#include "nav/dynamic_field_planner.h"
#include "nav/floor_plane.h"
#include "nav/flow_prior.h"
#include "nav/harmonic_planner.h"
#include "nav/pose2.h"
#include "nav/potential_field_planner.h"
#include "nav/row_ranges.h"

namespace fbn::robot {
namespace {

template <typename Options>
void AppendProblems(std::ostringstream& out, const std::string& prefix, const Options& options) {
  std::istringstream lines(options.Problems());
  for (std::string line; std::getline(lines, line);) out << prefix << line << "\n";
}

}  // namespace

Eigen::Vector2d WorldToBase(const nav::Pose2& pose, const Eigen::Vector2d& p_W) {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  const Eigen::Vector2d d = p_W - Eigen::Vector2d(pose.x_m, pose.y_m);
  return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
}

const char* ToString(CycleKind kind) {
  switch (kind) {
    case CycleKind::kPlanned:
      return "planned";
    case CycleKind::kTurnToGoal:
      return "turn_to_goal";
    case CycleKind::kSearchTurn:
      return "search_turn";
    case CycleKind::kNoPath:
      return "no_path";
    case CycleKind::kMotionFailed:
      return "motion_failed";
    case CycleKind::kViewsUnusable:
      return "views_unusable";
  }
  return "?";
}

const char* ToString(NavigationOutcome outcome) {
  switch (outcome) {
    case NavigationOutcome::kGoalReached:
      return "goal_reached";
    case NavigationOutcome::kNoPath:
      return "no_path";
    case NavigationOutcome::kCycleBudget:
      return "cycle_budget";
    case NavigationOutcome::kFault:
      return "fault";
    case NavigationOutcome::kStopped:
      return "stopped";
    case NavigationOutcome::kViewsUnusable:
      return "views_unusable";
  }
  return "?";
}

FrameFreshness JudgeFrame(double timestamp_s, std::optional<double> motion_end_s,
                          std::optional<double> first_view_s) {
  if (motion_end_s && !(timestamp_s >= *motion_end_s)) return FrameFreshness::kBeforeMotionEnd;
  if (first_view_s && !(timestamp_s > *first_view_s)) return FrameFreshness::kNotAfterFirstView;
  return FrameFreshness::kFresh;
}

NavigatorOptions NavigatorOptions::ForBasicObstacleMap() {
  NavigatorOptions o;
  o.plan_on_checked_obstacles = false;
  o.clearance_margin_m = 0.06;
  o.tight_clearance_margin_m = 0.02;
  o.leg_clearance_m = 0.02;
  return o;
}

std::string ContactOptions::Problems() const {
  std::ostringstream p;
  auto at_least = [&](double v, double least, const char* name) {
    if (!(v >= least) || !std::isfinite(v)) {
      p << name << " must be finite and >= " << least << ", is " << v << "\n";
    }
  };
  if (!(cell_m > 0.0) || !std::isfinite(cell_m)) {
    p << "cell_m must be finite and > 0, is " << cell_m << "\n";
  }
  at_least(min_run_px, 1, "min_run_px");
  at_least(low_run_px, 1, "low_run_px");
  at_least(border_rows_px, 0, "border_rows_px");
  at_least(neighbour_m, 0.0, "neighbour_m");
  at_least(bump_offset_m, 0.0, "bump_offset_m");
  at_least(swept_margin_m, 0.0, "swept_margin_m");
  at_least(bump_arc_points, 1, "bump_arc_points");
  if (!(bump_arc_fraction >= 0.0 && bump_arc_fraction <= 1.0)) {
    p << "bump_arc_fraction must lie in [0, 1], is " << bump_arc_fraction << "\n";
  }
  return p.str();
}

std::string NavigatorOptions::Problems() const {
  std::ostringstream p;
  auto positive = [&](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) p << name << " must be finite and > 0, is " << v << "\n";
  };
  positive(baseline_m, "baseline_m");
  positive(baseline_step_m, "baseline_step_m");
  if (!(min_baseline_m > 0.0 && min_baseline_m <= baseline_m)) {
    p << "min_baseline_m must lie in (0, baseline_m], is " << min_baseline_m << "\n";
  }
  positive(goal_radius_m, "goal_radius_m");
  positive(max_drive_per_cycle_m, "max_drive_per_cycle_m");
  positive(look_ahead_m, "look_ahead_m");
  positive(max_goal_bearing_rad, "max_goal_bearing_rad");
  positive(search_turn_rad, "search_turn_rad");
  positive(motion_timeout_s, "motion_timeout_s");
  if (!(finish_drive_m >= 0.0)) p << "finish_drive_m must be >= 0, is " << finish_drive_m << "\n";
  if (!(clearance_margin_m >= 0.0)) {
    p << "clearance_margin_m must be >= 0, is " << clearance_margin_m << "\n";
  }
  if (!(tight_clearance_margin_m >= 0.0 && tight_clearance_margin_m <= clearance_margin_m)) {
    p << "tight_clearance_margin_m must lie in [0, clearance_margin_m = " << clearance_margin_m
      << "], is " << tight_clearance_margin_m << "\n";
  }
  if (!(leg_clearance_m >= 0.0)) {
    p << "leg_clearance_m must be >= 0, is " << leg_clearance_m << "\n";
  }
  if (!(stand_in_backoff_m >= 0.0)) {
    p << "stand_in_backoff_m must be >= 0, is " << stand_in_backoff_m << "\n";
  }
  if (!(occlusion_depth_fraction > 0.0 && occlusion_depth_fraction <= 1.0)) {
    p << "occlusion_depth_fraction must lie in (0, 1], is " << occlusion_depth_fraction << "\n";
  }
  if (!(retreat_m >= 0.0)) p << "retreat_m must be >= 0, is " << retreat_m << "\n";
  if (max_cycles < 1) p << "max_cycles must be >= 1, is " << max_cycles << "\n";
  if (!(min_view_contrast_ratio >= 0.0) || !std::isfinite(min_view_contrast_ratio)) {
    p << "min_view_contrast_ratio must be finite and >= 0, is " << min_view_contrast_ratio << "\n";
  }
  if (fresh_frame_grabs < 1) {
    p << "fresh_frame_grabs must be >= 1, is " << fresh_frame_grabs << "\n";
  }
  if (plan_downsample < 1) p << "plan_downsample must be >= 1, is " << plan_downsample << "\n";
  if (!(source_band > 0.0 && source_band <= 1.0)) {
    p << "source_band must lie in (0, 1], is " << source_band << "\n";
  }
  if (!(source_min_conductivity >= nav::kBlockedConductivity && source_min_conductivity <= 1.0)) {
    p << "source_min_conductivity must lie in [" << nav::kBlockedConductivity << ", 1], is "
      << source_min_conductivity << "\n";
  }
  if (!(source_width > 0.0 && source_width <= 0.5)) {
    p << "source_width must lie in (0, 0.5], is " << source_width << "\n";
  }
  if (!(plan_range_m >= look_ahead_m) || !std::isfinite(plan_range_m)) {
    p << "plan_range_m must be finite and >= look_ahead_m, is " << plan_range_m << "\n";
  }
  if (no_path_cycles < 1) p << "no_path_cycles must be >= 1, is " << no_path_cycles << "\n";
  if (!(memory_unknown_conductivity >= nav::kBlockedConductivity &&
        memory_unknown_conductivity <= 1.0)) {
    p << "memory_unknown_conductivity must lie in [" << nav::kBlockedConductivity << ", 1], is "
      << memory_unknown_conductivity << "\n";
  }
  if (!(memory_margin_m >= 0.0) || !std::isfinite(memory_margin_m)) {
    p << "memory_margin_m must be finite and >= 0, is " << memory_margin_m << "\n";
  }
  if (!(memory_range_m > 0.0 && memory_range_m <= plan_range_m)) {
    p << "memory_range_m must lie in (0, plan_range_m], is " << memory_range_m << "\n";
  }
  if (memory_stall_cycles < 1) {
    p << "memory_stall_cycles must be >= 1, is " << memory_stall_cycles << "\n";
  }
  if (!(memory_progress_m >= 0.0) || !std::isfinite(memory_progress_m)) {
    p << "memory_progress_m must be finite and >= 0, is " << memory_progress_m << "\n";
  }
  if (!(memory_min_aim_m >= 0.0) || !std::isfinite(memory_min_aim_m)) {
    p << "memory_min_aim_m must be finite and >= 0, is " << memory_min_aim_m << "\n";
  }
  if (memory_no_path_cycles < 1) {
    p << "memory_no_path_cycles must be >= 1, is " << memory_no_path_cycles << "\n";
  }
  if (!(face_min_height_m >= 0.0 && face_min_height_m < face_max_height_m) ||
      !std::isfinite(face_max_height_m)) {
    p << "face_min_height_m and face_max_height_m must satisfy 0 <= min < max < inf, are "
      << face_min_height_m << " and " << face_max_height_m << "\n";
  }
  if (!(face_range_m > 0.0 && face_range_m <= plan_range_m)) {
    p << "face_range_m must lie in (0, plan_range_m], is " << face_range_m << "\n";
  }
  if (face_stride_px < 1) p << "face_stride_px must be >= 1, is " << face_stride_px << "\n";
  if (face_min_points < 1) p << "face_min_points must be >= 1, is " << face_min_points << "\n";
  if (!MakePlannerByName(planner)) {
    p << "planner must be df, potential, harmonic or astar, is \"" << planner << "\"\n";
  }
  if (!MakePlannerByName(memory_planner)) {
    p << "memory_planner must be df, potential, harmonic or astar, is \"" << memory_planner
      << "\"\n";
  }
  AppendProblems(p, "flow.", flow);
  AppendProblems(p, "floor_motion.", floor_motion);
  AppendProblems(p, "depth.", depth);
  AppendProblems(p, "obstacles.", obstacles);
  AppendProblems(p, "floor_layer.", floor_layer);
  AppendProblems(p, "enlargement.", enlargement);
  AppendProblems(p, "rcm.", rcm);
  AppendProblems(p, "floor_memory.", floor_memory);
  AppendProblems(p, "contacts.", contacts);
  AppendProblems(p, "pose_correction.", pose_correction);
  AppendProblems(p, "view_quality.", view_quality);
  return p.str();
}

void NavigatorOptions::Validate() const {
  const std::string problems = Problems();
  if (!problems.empty()) throw std::invalid_argument("bad NavigatorOptions:\n" + problems);
}

NavigatorOptions ScaledToImageWidth(const NavigatorOptions& options, int width_px) {
  if (width_px == kTunedImageWidth_px) return options;
  const double s = static_cast<double>(width_px) / kTunedImageWidth_px;
  const auto count = [s](int n) { return std::max(1, static_cast<int>(std::lround(n * s))); };
  NavigatorOptions o = options;
  o.plan_downsample = count(o.plan_downsample);
  o.depth.min_parallax_px *= s;
  o.depth.texture_window_sigma_px *= s;
  o.depth.texture_presmoothing_sigma_px *= s;
  o.depth.min_texture_eigenvalue /= s * s;
  o.obstacles.derivative_step_px = count(o.obstacles.derivative_step_px);
  o.obstacles.unknown_bottom_rows = count(o.obstacles.unknown_bottom_rows);
  o.floor_motion.sample_stride_px = count(o.floor_motion.sample_stride_px);
  o.face_stride_px = count(o.face_stride_px);
  o.floor_motion.cauchy_scale_px *= s;
  o.floor_motion.inlier_threshold_px *= s;
  const auto half = [s](int n) { return static_cast<int>(std::lround(n * s)); };  // 0 stays 0
  o.floor_layer.search_half_width_px = half(o.floor_layer.search_half_width_px);
  o.floor_layer.window_half_width_px = half(o.floor_layer.window_half_width_px);
  o.floor_layer.window_half_height_px = half(o.floor_layer.window_half_height_px);
  o.floor_layer.uniform_edge_reach_px = half(o.floor_layer.uniform_edge_reach_px);
  o.floor_layer.uniform_min_area_px =
      std::max(1, static_cast<int>(std::lround(o.floor_layer.uniform_min_area_px * s * s)));
  o.floor_layer.uniform_max_eigenvalue /= s * s;
  return o;
}

std::unique_ptr<nav::Planner> MakePlannerByName(const std::string& name) {
  if (name == "df") return std::make_unique<nav::DynamicFieldPlanner>();
  if (name == "potential") return std::make_unique<nav::PotentialFieldPlanner>();
  if (name == "harmonic") return std::make_unique<nav::HarmonicPlanner>();
  if (name == "astar") return std::make_unique<nav::AStarPlanner>();
  return nullptr;
}

Navigator::Impl::Impl(Camera& c, Robot& r, const NavigatorSetup& s, const NavigatorOptions& o)
    : camera(c),
      robot(r),
      setup(s),
      options(o.scale_to_image_width ? ScaledToImageWidth(o, c.model().width_px()) : o),
      flow(o.flow),
      planner(MakePlannerByName(o.planner)),
      memory_planner(MakePlannerByName(o.memory_planner)),
      floor_C(nav::FloorPlane::FromCameraPose(s.X_BC)),
      enlarger(c.model(), floor_C, s.robot_radius_m + options.clearance_margin_m,
               options.enlargement),
      estimate(o.pose_correction),
      floor_map(o.floor_memory),
      enclosure_map(o.floor_memory) {
  TabulateCellFloor();
}

NavigationResult Navigator::Impl::Run(const Eigen::Vector2d& goal_W,
                                      const std::function<void(const CycleRecord&)>& on_cycle_fn) {
  on_cycle = &on_cycle_fn;
  run_result = {};
  no_path_streak = 0;
  best_goal_distance_m = std::numeric_limits<double>::infinity();
  last_progress_cycle = 0;
  for (int cycle = 0; cycle < options.max_cycles; ++cycle) {
    if (stopped()) return Finish(NavigationOutcome::kStopped, cycle);
    CycleRecord record;
    record.index = cycle;
    record.odometry_start_W = robot.odometry_pose();
    record.pose_start_W = Pose();
    if (Arrived(record.pose_start_W, goal_W)) return Finish(NavigationOutcome::kGoalReached, cycle);
    const Step step = Cycle(goal_W, record);
    if (step.kind == Step::Kind::kEndRun) return Finish(step.outcome, cycle + 1);
  }
  return Finish(
      Arrived(Pose(), goal_W) ? NavigationOutcome::kGoalReached : NavigationOutcome::kCycleBudget,
      options.max_cycles);
}

Navigator::Impl::Step Navigator::Impl::Cycle(const Eigen::Vector2d& goal_W, CycleRecord& record) {
  const MemoryVerdict memory = ChooseAim(goal_W, record);
  if (EnclosedLongEnough(memory)) return NoPath(record);
  if (const Step s = ContinueSearch(record); Ends(s)) return s;
  if (const Step s = TurnToAim(record); Ends(s)) return s;
  nav::Pose2 pose1_W;
  if (const Step s = PerceiveCycle(record, pose1_W); Ends(s)) return s;
  Clock::time_point t = Clock::now();
  // A view of noise is no evidence: it adds nothing to the memories.
  if (ViewUsable(record)) Remember(record, pose1_W, record.motion.refined);
  BlockBumps(record.plan_grid, pose1_W);
  // The new view may complete the enclosure: say so now rather than drive this cycle's plan.
  const nav::Pose2 here = Pose();
  if (EnclosedLongEnough(EnclosureVerdict(enclosure_map, {here.x_m, here.y_m}, goal_W))) {
    record.stage_ms["plan"] = MillisecondsSince(t);
    return NoPath(record);
  }
  const ViewPlan plan = PlanOnView(record, pose1_W, t);
  if (const Step s = JudgePlan(plan, memory, record, t); Ends(s)) return s;
  const bool stand_in = !(record.goal_is_final && record.goal == plan.target);
  return DrivePlan(LegsToDrive(plan.plan, stand_in, pose1_W, record), record);
}

NavigationResult Navigator::Impl::Finish(NavigationOutcome outcome, int cycles) {
  if (stopped() && outcome != NavigationOutcome::kGoalReached)
    outcome = NavigationOutcome::kStopped;
  if (outcome == NavigationOutcome::kFault || outcome == NavigationOutcome::kStopped) {
    const Clock::time_point noticed = Clock::now();
    run_result.halt_status = robot.Halt();
    run_result.halt_latency_s = std::chrono::duration<double>(Clock::now() - noticed).count();
  }
  run_result.outcome = outcome;
  run_result.cycles = cycles;
  run_result.bumps = bumps;
  run_result.final_pose_W = Pose();
  return run_result;
}

bool Navigator::Impl::ViewUsable(const CycleRecord& record) const {
  return record.view_quality &&
         record.view_quality->contrast_ratio >= options.min_view_contrast_ratio;
}

bool Navigator::Impl::Arrived(const nav::Pose2& pose, const Eigen::Vector2d& goal_W) const {
  return WorldToBase(pose, goal_W).norm() <= options.goal_radius_m;
}

void Navigator::Impl::Emit(const CycleRecord& record) const {
  if (on_cycle != nullptr && *on_cycle) (*on_cycle)(record);
}

Navigator::Impl::Step Navigator::Impl::NoPath(CycleRecord& record) {
  record.kind = CycleKind::kNoPath;
  Emit(record);
  return EndRun(NavigationOutcome::kNoPath);
}

Navigator::Navigator(Camera& camera, Robot& robot, const NavigatorSetup& setup,
                     const NavigatorOptions& options) {
  options.Validate();
  if (!(setup.robot_radius_m > 0.0)) {
    throw std::invalid_argument("NavigatorSetup: robot_radius_m must be positive");
  }
  impl_ = std::make_unique<Impl>(camera, robot, setup, options);
}

Navigator::~Navigator() = default;

NavigationResult Navigator::Run(const Eigen::Vector2d& goal_W,
                                const std::function<void(const CycleRecord&)>& on_cycle,
                                const std::atomic<bool>* stop) {
  impl_->stop = stop;
  return impl_->Run(goal_W, on_cycle);
}

const NavigatorOptions& Navigator::options() const { return impl_->options; }
const FloorMemory& Navigator::floor_memory() const { return impl_->floor_map; }

const FloorMemory& Navigator::enclosure_memory() const { return impl_->enclosure_map; }

MemoryVerdict Navigator::JudgeEnclosureOf(const FloorMemory& memory, const Eigen::Vector2d& here_W,
                                          const Eigen::Vector2d& goal_W) const {
  return impl_->EnclosureVerdict(memory, here_W, goal_W);
}

}  // namespace fbn::robot
