#include "robot/navigator/navigator.h"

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

using Clock = std::chrono::steady_clock;

/// Squared distance a leg may come nearer a contact already within reach before it counts as
/// approaching it, m².
constexpr double kLegApproachTol_m2 = 1e-6;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Whether an obstacle-map value counts as an obstacle (unknown does not).
bool IsObstacle(float v) { return std::isfinite(v) && v >= nav::kDefaultObstacleThreshold; }

Eigen::Vector2d WorldToBase(const nav::Pose2& pose, const Eigen::Vector2d& p_W) {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  const Eigen::Vector2d d = p_W - Eigen::Vector2d(pose.x_m, pose.y_m);
  return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
}

// Each cell the minimum of its factor × factor block (partial blocks at the edges included).
cv::Mat MinPool(const cv::Mat& rho, int factor) {
  if (factor == 1) return rho.clone();
  const int cols = (rho.cols + factor - 1) / factor, rows = (rho.rows + factor - 1) / factor;
  cv::Mat out(rows, cols, CV_64FC1, cv::Scalar(1.0));
  // Cell by cell along the row (no division per pixel), each cell's pixels in column order.
  for (int y = 0; y < rho.rows; ++y) {
    const double* in = rho.ptr<double>(y);
    double* o = out.ptr<double>(y / factor);
    for (int cell = 0, x0 = 0; cell < cols; ++cell, x0 += factor) {
      const int x1 = std::min(x0 + factor, rho.cols);
      double m = o[cell];
      for (int x = x0; x < x1; ++x) m = std::min(m, in[x]);
      o[cell] = m;
    }
  }
  return out;
}

// The conducting cell of `source`'s 8-connected region (no corner cutting) of least d2 (a squared
// distance to where the robot wants to go); nullopt when the source does not conduct.
std::optional<nav::GridCell> NearestReachable(const cv::Mat& grid, nav::GridCell source,
                                              const std::function<double(nav::GridCell)>& d2) {
  std::optional<nav::GridCell> best;
  double best_d2 = 0.0;
  ForEachReachable(grid, source, [&](nav::GridCell c) {
    const double d = d2(c);
    if (!best || d < best_d2) {
      best = c;
      best_d2 = d;
    }
    return true;
  });
  return best;
}

template <typename Options>
void AppendProblems(std::ostringstream& out, const std::string& prefix, const Options& options) {
  std::istringstream lines(options.Problems());
  for (std::string line; std::getline(lines, line);) out << prefix << line << "\n";
}

// Cells whose centre pixel sees the floor farther than range_m (or not at all) insulate: depth
// from the baseline is too poor there to plan through.
void BlockBeyondRange(cv::Mat& grid, const nav::PinholeCamera& camera, const nav::FloorPlane& floor,
                      int factor, double range_m) {
  for (int y = 0; y < grid.rows; ++y) {
    double* row = grid.ptr<double>(y);
    for (int x = 0; x < grid.cols; ++x) {
      const double k = std::min((x + 0.5) * factor - 0.5, camera.width_px() - 1.0);
      const double l = std::min((y + 0.5) * factor - 0.5, camera.height_px() - 1.0);
      const double z = floor.Depth(camera.Normalized(k, l));
      if (z == nav::kInvalidDepth_m || z > range_m) row[x] = 0.0;
    }
  }
}

// Whether every cell of the straight line a → b (sampled at a quarter cell) conducts.
bool LineOfSight(const cv::Mat& grid, nav::GridCell a, nav::GridCell b) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const int steps = static_cast<int>(std::ceil(4.0 * std::max(std::abs(dx), std::abs(dy))));
  for (int i = 0; i <= steps; ++i) {
    const double t = steps > 0 ? double(i) / steps : 0.0;
    const nav::GridCell c{static_cast<int>(std::lround(a.x + t * dx)),
                          static_cast<int>(std::lround(a.y + t * dy))};
    if (!nav::IsConducting(grid, c)) return false;
  }
  return true;
}

}  // namespace

std::optional<nav::GridCell> SourceCell(const cv::Mat& grid, double band, double width,
                                        const std::function<bool(nav::GridCell)>& acceptable) {
  const int cx = grid.cols / 2, bottom = grid.rows - 1;
  const int max_dy = static_cast<int>(band * grid.rows),
            max_dx = static_cast<int>(width * grid.cols);
  std::optional<nav::GridCell> best;
  double best_d2 = 0.0;
  for (int dy = 0; dy <= max_dy; ++dy) {
    for (int dx = -max_dx; dx <= max_dx; ++dx) {
      const nav::GridCell c{cx + dx, bottom - dy};
      if (!nav::IsConducting(grid, c)) continue;
      const double d2 = double(dx) * dx + double(dy) * dy;
      if (best && d2 >= best_d2) continue;
      if (acceptable && !acceptable(c)) continue;
      best = c;
      best_d2 = d2;
    }
  }
  return best;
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

std::vector<nav::MotionCommand> WaypointCommands(const nav::Pose2& pose_W,
                                                 const std::vector<Eigen::Vector2d>& waypoints_W) {
  std::vector<nav::MotionCommand> commands;
  Eigen::Vector2d at(pose_W.x_m, pose_W.y_m);
  double heading = pose_W.yaw_rad;
  for (const Eigen::Vector2d& w : waypoints_W) {
    const Eigen::Vector2d leg = w - at;
    const double length = leg.norm();
    if (length < 1e-6) continue;
    const double turn = nav::WrapAngle(std::atan2(leg.y(), leg.x()) - heading);
    if (std::abs(turn) > 1e-9) commands.push_back({nav::MotionCommand::Kind::kRotate, turn});
    commands.push_back({nav::MotionCommand::Kind::kTranslate, length});
    heading += turn;
    at = w;
  }
  return commands;
}

namespace {

// The last stages of PerceivePair on the record's basic obstacle map: enlargement by `enlarger`,
// the RCM and the planning grid; adds their times to the record's stage_ms. The navigator's
// second try (tight_clearance_margin_m) calls it again with its tighter enlarger.
void EnlargeAndGrid(const nav::PinholeCamera& model, const nav::FloorPlane& floor_C,
                    const NavigatorOptions& options, nav::ObstacleEnlarger& enlarger,
                    CycleRecord& record) {
  Clock::time_point t = Clock::now();
  record.enlarged_obstacles = enlarger.Enlarge(record.obstacles);
  record.stage_ms["enlargement"] += MillisecondsSince(t);
  t = Clock::now();
  record.conductivity = nav::RelativeConductivityMap(record.enlarged_obstacles, options.rcm);
  record.plan_grid = MinPool(record.conductivity, options.plan_downsample);
  BlockBeyondRange(record.plan_grid, model, floor_C, options.plan_downsample, options.plan_range_m);
  record.stage_ms["rcm"] += MillisecondsSince(t);
}

}  // namespace

void PerceivePair(const nav::PinholeCamera& model, const nav::FloorPlane& floor_C,
                  const NavigatorOptions& options, nav::LkHsFlow& flow,
                  nav::ObstacleEnlarger& enlarger, CycleRecord& record) {
  Clock::time_point t = Clock::now();
  record.prior_flow = nav::FloorPriorFlow(model, floor_C, record.X_C2C1_odometry);
  record.flow = flow.Compute(record.frame1.image, record.frame2.image, &record.prior_flow);
  record.stage_ms["flow"] = MillisecondsSince(t);

  t = Clock::now();
  // The texture test's eigenvalues depend on image 1 alone: they run beside the motion fit, whose
  // many short passes keep a second thread only partly busy. Each gives the same bytes on any
  // thread count, so the pair does too.
  cv::Mat texture;
  nav::PairEvidence pair{record.frame1.image, record.frame2.image, record.flow, {}, {}};
  const bool check = options.plan_on_checked_obstacles;
  nav::SideBySide(
      record.frame1.image.total(),
      [&] {
        record.motion = nav::RefineMotionOnFloor(record.flow, model, floor_C,
                                                 record.X_C2C1_odometry, options.floor_motion);
      },
      [&] {
        texture = nav::TextureEigenvalue(record.frame1.image, options.depth.texture_window_sigma_px,
                                         options.depth.texture_presmoothing_sigma_px,
                                         check ? &pair.larger_eigenvalue : nullptr);
      });
  record.depth = nav::DepthFromFlowAndTexture(record.flow, std::move(texture), model,
                                              record.motion.X_C2C1, options.depth);
  record.stage_ms["depth"] = MillisecondsSince(t);

  t = Clock::now();
  if (check) {
    pair.X_C2C1 = record.motion.X_C2C1;
    record.obstacles =
        nav::ObstacleMapFromPair(record.depth.depth_m, model, floor_C, pair, options.obstacles,
                                 options.floor_layer, &record.basic_obstacles);
  } else {
    record.basic_obstacles =
        nav::BasicObstacleMap(record.depth.depth_m, model, floor_C, options.obstacles);
    record.obstacles = record.basic_obstacles;
  }
  record.stage_ms["obstacles"] = MillisecondsSince(t);
  EnlargeAndGrid(model, floor_C, options, enlarger, record);
}

struct Navigator::Impl {
  Camera& camera;
  Robot& robot;
  NavigatorSetup setup;
  NavigatorOptions options;
  nav::LkHsFlow flow;
  std::unique_ptr<nav::Planner> planner;
  std::unique_ptr<nav::Planner> memory_planner;  ///< on the floor memory's grid
  nav::FloorPlane floor_C;  ///< the floor z = 0 of B seen from C (the mount is rigid)
  /// By the robot's radius plus clearance_margin_m: the sweeps are fixed by the rigid mount.
  nav::ObstacleEnlarger enlarger;
  /// By the radius plus tight_clearance_margin_m, for the second try: made when first needed
  /// (its tables take a third of a second), never when the margins are equal.
  std::optional<nav::ObstacleEnlarger> tight_enlarger;
  std::vector<std::optional<Eigen::Vector2d>> cell_floor_B;  ///< TabulateCellFloor
  int plan_cols = 0;
  int bumps = 0;
  int side = 1;                 ///< the next baseline move's direction: +1 left, −1 right
  bool searching = false;       ///< the last cycle was a search turn
  bool search_pending = false;  ///< this cycle turned to search
  int search_sign = 1;          ///< the way the current search turns
  int search_turns = 0;         ///< turns of the current search
  /// Floor contacts of the obstacles seen so far, odometry W (one per contacts.cell_m cell).
  std::vector<Eigen::Vector2d> memory_W;
  std::unordered_set<std::int64_t> memory_cells;
  /// Where bump switches closed, odometry W.
  std::vector<Eigen::Vector2d> bumps_W;
  /// The last imaging cycle's obstacle contacts, low obstacles included (LastViewContacts),
  /// odometry W.
  std::vector<Eigen::Vector2d> last_view_W;
  /// What the views, the bumps and the drives said about the floor, odometry W.
  /// The pose: the odometry corrected by the views' measured motion.
  PoseEstimate estimate;
  FloorMemory floor_map;
  /// The floor memory's evidence and the obstacles' faces, from every imaging cycle
  /// (NavigatorOptions::face_min_points): it alone judges that the goal is enclosed.
  FloorMemory enclosure_map;
  int enclosure_updates = 0;  ///< imaging cycles the enclosure memory has taken in
  int enclosed_streak = 0;    ///< of which the last ones showed the goal enclosed
  int enclosed_seen_at = -1;  ///< enclosure_updates at the last enclosed verdict
  HalStatus record_status;    ///< the fault of the last failed motion
  /// When the last motion ended, on the robot's clock (nullopt before the first).
  std::optional<double> last_motion_end_s;
  const std::atomic<bool>* stop = nullptr;  ///< Run's stop flag (may be null)
  bool stopped() const { return stop != nullptr && stop->load(); }

  // Turns search_turn_rad toward the half of the planning grid's bottom band that conducts more
  // (left when the record has no grid). False when the HAL failed (record_status says why).
  bool SearchTurn(CycleRecord& record) {
    record.kind = CycleKind::kSearchTurn;
    double left = 0.0, right = 0.0;
    const cv::Mat& g = record.plan_grid;
    for (int y = g.rows - 1 - static_cast<int>(options.source_band * g.rows); y >= 0 && y < g.rows;
         ++y) {
      for (int x = 0; x < g.cols; ++x) (x < g.cols / 2 ? left : right) += g.at<double>(y, x);
    }
    // A search keeps turning the way it started, so it sweeps instead of rocking.
    if (!searching) search_sign = left >= right ? 1 : -1;
    const double turn = search_sign * options.search_turn_rad;
    record.commands = {{nav::MotionCommand::Kind::kRotate, turn}};
    const MotionResult m = Drive(record.commands.front(), record);
    record.commands_driven = 1;
    search_pending = true;
    ++search_turns;
    record_status = m.status;
    return m.outcome != MotionOutcome::kFault;
  }

  Impl(Camera& c, Robot& r, const NavigatorSetup& s, const NavigatorOptions& o)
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

  // Where the robot is, odometry W: the odometry corrected by the views (PoseEstimate).
  nav::Pose2 Pose() const { return estimate.Corrected(robot.odometry_pose()); }

  // Starts a motion and waits for it; counts bumps; backs off after one.
  MotionResult Drive(const nav::MotionCommand& command, CycleRecord& record) {
    if (stopped())
      return {MotionOutcome::kFault, std::nullopt, {HalError::kInterrupted, "stopped"}};
    const HalStatus started = command.kind == nav::MotionCommand::Kind::kRotate
                                  ? robot.RotateRelative(command.value)
                                  : robot.TranslateRelative(command.value);
    if (!started.ok()) return {MotionOutcome::kFault, std::nullopt, started};
    const nav::Pose2 odometry_before = robot.odometry_pose();
    const nav::Pose2 before = estimate.Corrected(odometry_before);
    MotionResult result = robot.WaitUntilIdle(options.motion_timeout_s);
    last_motion_end_s = result.end_time_s;
    estimate.Travelled(odometry_before, robot.odometry_pose());
    if (result.outcome == MotionOutcome::kDone) {
      const nav::Pose2 after = Pose();
      Forget({before.x_m, before.y_m}, {after.x_m, after.y_m});
      for (FloorMemory* map : {&floor_map, &enclosure_map}) {
        map->MarkSwept({before.x_m, before.y_m}, {after.x_m, after.y_m},
                       setup.robot_radius_m - options.contacts.swept_margin_m);
      }
    }
    if (result.outcome == MotionOutcome::kBumped) {
      ++bumps;
      record.bump = result.bump;
      if (result.bump) RememberBump(*result.bump);
      if (command.kind == nav::MotionCommand::Kind::kTranslate && options.retreat_m > 0.0) {
        const double back = command.value > 0.0 ? -options.retreat_m : options.retreat_m;
        const nav::Pose2 odometry_bumped = robot.odometry_pose();
        if (robot.TranslateRelative(back).ok()) {
          last_motion_end_s = robot.WaitUntilIdle(options.motion_timeout_s).end_time_s;
        }
        estimate.Travelled(odometry_bumped, robot.odometry_pose());
      }
    }
    return result;
  }

  // The floor point (B frame) of a plan-grid cell's centre pixel; nullopt off the floor.
  std::optional<Eigen::Vector2d> CellToFloor_B(nav::GridCell cell) const {
    return cell_floor_B[static_cast<std::size_t>(cell.y) * plan_cols + cell.x];
  }

  // The floor point (B frame) of every planning-grid cell (row-major, plan_cols wide): the
  // mount is rigid, so they are the same in every cycle.
  void TabulateCellFloor() {
    const int f = options.plan_downsample;
    const nav::PinholeCamera& model = camera.model();
    plan_cols = (model.width_px() + f - 1) / f;
    const int plan_rows = (model.height_px() + f - 1) / f;
    cell_floor_B.clear();
    for (int y = 0; y < plan_rows; ++y) {
      for (int x = 0; x < plan_cols; ++x) {
        const double k = std::min((x + 0.5) * f - 0.5, model.width_px() - 1.0);
        const double l = std::min((y + 0.5) * f - 0.5, model.height_px() - 1.0);
        const Eigen::Vector3d p = model.Normalized(k, l);
        const double z = floor_C.Depth(p);
        if (z == nav::kInvalidDepth_m) {
          cell_floor_B.emplace_back(std::nullopt);
          continue;
        }
        const Eigen::Vector3d X_B = setup.X_BC * (z * p);
        cell_floor_B.emplace_back(Eigen::Vector2d(X_B.x(), X_B.y()));
      }
    }
  }

  // The floor point (W) of pixel (k, l) of a view from X_WC (eq. 2.3); nullopt where the pixel
  // does not see the floor or sees it beyond range_m.
  std::optional<Eigen::Vector2d> FloorPoint_W(const Eigen::Isometry3d& X_WC, int k, int l,
                                              double range_m) const {
    const Eigen::Vector3d p = camera.model().Normalized(k, l);
    const double z = floor_C.Depth(p);
    if (z == nav::kInvalidDepth_m || z > range_m) return std::nullopt;
    return (X_WC * (z * p)).head<2>();
  }

  // Adds the floor contacts of this cycle's obstacles to the contact memory: in every second
  // column, the lowest pixel of the lowest run of contacts.min_run_px obstacle pixels (specks of
  // noise are not obstacles), above a border of contacts.border_rows_px, mapped to the floor
  // (eq. 2.3) and W. The floor memory takes the same columns within memory_range_m: the free pixels
  // below that contact (every second row) are free floor at their floor point, and the contact an
  // obstacle if a neighbouring column has one within contacts.neighbour_m (an obstacle's edge is
  // a line, a speck of noise a point). Above the contact the column shows the obstacle's face,
  // whose pixels the obstacle map may call free: their floor points lie behind it, unseen.
  // Without a refined motion (`refined` false: a view mostly of obstacles, whose depth has the
  // odometry's motion) only the enclosure memory takes the view, with the faces (FaceCells).
  void Remember(const CycleRecord& record, const nav::Pose2& pose1, bool refined) {
    const cv::Mat& o = record.basic_obstacles;
    const Eigen::Isometry3d X_WC = nav::RobotInWorld(pose1) * setup.X_BC;
    std::vector<Eigen::Vector2d> free_W;
    std::vector<std::vector<Eigen::Vector2d>> base_W((o.cols + 1) / 2);  // per searched column
    for (int k = 0; k < o.cols; k += 2) {
      int run = 0;
      for (int l = o.rows - 1 - options.contacts.border_rows_px; l >= 0; --l) {
        const float v = o.at<float>(l, k);
        const bool obstacle = IsObstacle(v);
        run = obstacle ? run + 1 : 0;
        if (std::isfinite(v) && !obstacle && l % 2 == 0) {
          if (const auto p = FloorPoint_W(X_WC, k, l, options.memory_range_m)) free_W.push_back(*p);
        }
        if (run < options.contacts.min_run_px) continue;
        const int contact_l = l + options.contacts.min_run_px - 1;  // the run's lowest pixel
        if (const auto p = FloorPoint_W(X_WC, k, contact_l, options.plan_range_m); p && refined) {
          AddContact(*p);
        }
        if (const auto p = FloorPoint_W(X_WC, k, contact_l, options.memory_range_m)) {
          base_W[k / 2].push_back(*p);
        }
        break;  // above: the obstacle's face
      }
    }
    if (!options.use_floor_memory) return;
    std::vector<Eigen::Vector2d> obstacle_W;
    const double neighbour2_m2 = options.contacts.neighbour_m * options.contacts.neighbour_m;
    for (std::size_t i = 0; i < base_W.size(); ++i) {
      for (const Eigen::Vector2d& p : base_W[i]) {
        bool supported = false;
        for (std::size_t j = i == 0 ? 1 : i - 1; j <= i + 1 && j < base_W.size() && !supported;
             j += 2) {
          for (const Eigen::Vector2d& q : base_W[j]) {
            if ((q - p).squaredNorm() <= neighbour2_m2) {
              supported = true;
              break;
            }
          }
        }
        if (supported) obstacle_W.push_back(p);
      }
    }
    const std::vector<Eigen::Vector2d> faces_W = FaceCells(record, X_WC);
    std::vector<Eigen::Vector2d> enclosure_W = obstacle_W;
    enclosure_W.insert(enclosure_W.end(), faces_W.begin(), faces_W.end());
    enclosure_map.Observe(free_W, enclosure_W);
    enclosure_map.Observe({}, faces_W);  // a face seen whole counts as two views' contact
    ++enclosure_updates;
    if (!refined) return;
    floor_map.Observe(free_W, obstacle_W);
    // A remembered contact where the views have since seen free floor more often than an
    // obstacle was a speck (a tile's grout line seen as an edge from afar): it would keep
    // blocking the first legs and baseline moves that cross it.
    std::erase_if(memory_W, [&](const Eigen::Vector2d& q) {
      return floor_map.State(q) == FloorCellState::kFree;
    });
  }

  // The centres of the enclosure memory's cells that hold at least face_min_points points of
  // obstacle faces in this view (NavigatorOptions::face_min_height_m): the points X_W = X_WC·Z·p
  // (eq. 2.3) of the planned-on obstacle map's obstacle pixels with a valid depth, in every
  // face_stride_px-th row and column, face_min_height_m to face_max_height_m above the floor and
  // within face_range_m of the camera on the floor.
  std::vector<Eigen::Vector2d> FaceCells(const CycleRecord& record,
                                         const Eigen::Isometry3d& X_WC) const {
    const cv::Mat& o = record.obstacles;
    const cv::Mat& depth_m = record.depth.depth_m;
    const Eigen::Vector2d camera_W = X_WC.translation().head<2>();
    std::map<std::pair<int, int>, int> points;  // ordered: the same bytes on every run
    const int stride = options.face_stride_px;
    for (int l = 0; l < o.rows; l += stride) {
      for (int k = 0; k < o.cols; k += stride) {
        if (!IsObstacle(o.at<float>(l, k))) continue;
        const float z = depth_m.at<float>(l, k);
        if (z == nav::kInvalidDepth_m || !(z > 0.0f)) continue;
        const Eigen::Vector3d X_W =
            X_WC * (static_cast<double>(z) * camera.model().Normalized(k, l));
        if (X_W.z() < options.face_min_height_m || X_W.z() > options.face_max_height_m) continue;
        if ((X_W.head<2>() - camera_W).norm() > options.face_range_m) continue;
        if (const std::optional<FloorCell> c = enclosure_map.CellOf(X_W.head<2>())) {
          ++points[{c->x, c->y}];
        }
      }
    }
    std::vector<Eigen::Vector2d> cells_W;
    for (const auto& [cell, n] : points) {
      if (n >= options.face_min_points)
        cells_W.push_back(enclosure_map.CentreOf({cell.first, cell.second}));
    }
    return cells_W;
  }

  // The enclosure test's clearance: a robot a cell narrower than this one (the memory's cells lie
  // up to half a cell off the obstacles' faces on either side of a gap).
  double EnclosureClearance_m() const {
    return setup.robot_radius_m - enclosure_map.options().cell_m;
  }

  // The enclosure test's verdict on `map` (the enclosure memory, or a copy of it) on the way
  // from here_W to the goal; kNoJudgement without a floor memory or before the first view.
  MemoryVerdict EnclosureVerdict(const FloorMemory& map, const Eigen::Vector2d& here_W,
                                 const Eigen::Vector2d& goal_W) const {
    if (!options.use_floor_memory || map.Empty()) return MemoryVerdict::kNoJudgement;
    return JudgeEnclosure(map, here_W, goal_W, EnclosureClearance_m(), options.memory_margin_m,
                          options.memory_unknown_conductivity, options.goal_radius_m);
  }

  // Counts an enclosed verdict toward memory_no_path_cycles once per new view of the enclosure
  // memory (a turn adds no evidence); any other verdict ends the streak. True once it is reached.
  bool EnclosedLongEnough(MemoryVerdict verdict) {
    if (verdict != MemoryVerdict::kEnclosed) {
      enclosed_streak = 0;
      return false;
    }
    if (enclosed_seen_at == enclosure_updates) return false;
    enclosed_seen_at = enclosure_updates;
    return ++enclosed_streak >= options.memory_no_path_cycles;
  }

  // Where to aim this cycle: the goal, unless `steer` is set and the floor memory's plan from
  // `here` to the goal bends around something the memory holds; then the farthest point of that
  // plan in a straight line of sight (through the memory's conducting cells) from the robot, or
  // the plan's point memory_min_aim_m along it when that is nearer. The plan keeps the robot's
  // radius plus clearance_margin_m from the memory's obstacles. Sets the record's aim_W,
  // aim_is_goal and memory_path_W. The verdict: kEnclosed when the enclosure memory (the floor
  // memory's evidence and the obstacles' faces, FaceCells) shows no way to the goal
  // even through unknown floor, for a robot a cell narrower than it is (the memory's cells lie up
  // to half a cell off the obstacles' faces on either side of a gap); kWay when it shows one;
  // kNoJudgement without a memory, or with the robot or the goal in no conducting cell.
  MemoryVerdict AimFromMemory(const nav::Pose2& here, const Eigen::Vector2d& goal_W, bool steer,
                              CycleRecord& record) {
    record.aim_W = goal_W;
    record.aim_is_goal = true;
    const Eigen::Vector2d here_W(here.x_m, here.y_m);
    const MemoryVerdict verdict = EnclosureVerdict(enclosure_map, here_W, goal_W);
    if (verdict == MemoryVerdict::kEnclosed || floor_map.Empty()) return verdict;
    if (!steer) return verdict;
    const MemoryGrid g = MemoryGridBetween(
        floor_map, here_W, goal_W, setup.robot_radius_m + options.clearance_margin_m,
        options.memory_margin_m, options.memory_unknown_conductivity, options.goal_radius_m);
    const FloorWindow& w = g.window;
    const std::optional<nav::GridCell> start = g.start, goal = g.goal;
    if (!start || !goal || *start == *goal) return verdict;  // no steering
    if (LineOfSight(w.conductivity, *start, *goal)) return verdict;
    const nav::PlanResult plan = memory_planner->Plan(w.conductivity, *start, *goal);
    if (plan.status != nav::PlanStatus::kOk) return verdict;
    for (const nav::GridCell& c : plan.turning_points)
      record.memory_path_W.push_back(w.CentreOf(c));
    nav::GridCell aim = *start;
    bool in_sight = true;
    double along_m = 0.0;
    for (std::size_t i = 1; i < plan.points.size(); ++i) {
      const nav::GridCell c = plan.points[i];
      along_m += w.cell_m * std::hypot(c.x - plan.points[i - 1].x, c.y - plan.points[i - 1].y);
      in_sight = in_sight && LineOfSight(w.conductivity, *start, c);
      if (!in_sight && along_m > options.memory_min_aim_m) break;
      aim = c;
    }
    if (aim == *goal) return verdict;
    record.aim_W = w.CentreOf(aim);
    record.aim_is_goal = false;
    return verdict;
  }

  // The side and length of the next baseline move: the preferred side (alternating) if its
  // sideways leg keeps clear of the remembered contacts, else the other; where neither side has
  // room for baseline_m (a passage barely wider than the robot), the longest leg, in steps of
  // baseline_step_m down to min_baseline_m, that one side has room for (the depth is computed
  // from the motion measured, whatever its length). With no room at all the robot first backs
  // off retreat_m along its heading (the way it came) and moves baseline_m.
  double ChooseBaseline(CycleRecord& record) {
    const nav::Pose2 at = Pose();
    const Eigen::Vector2d here(at.x_m, at.y_m);
    auto clear = [&](int s, double length_m) {
      const double a = at.yaw_rad + s * M_PI / 2.0;
      return LegClear(here, here + length_m * Eigen::Vector2d(std::cos(a), std::sin(a)));
    };
    for (double length_m = options.baseline_m; length_m >= options.min_baseline_m - 1e-9;
         length_m -= options.baseline_step_m) {
      if (clear(side, length_m)) return length_m;
      if (clear(-side, length_m)) {
        side = -side;
        return length_m;
      }
    }
    Drive({nav::MotionCommand::Kind::kTranslate, -options.retreat_m}, record);
    return options.baseline_m;
  }

  // A closed bump switch is an obstacle touching the robot's edge somewhere in that switch's
  // sector (the switches are kBumpSwitchSpacing_rad apart): contacts.bump_arc_points contacts
  // spread evenly over the sector's middle bump_arc_fraction, just outside the edge.
  void RememberBump(const BumpReport& bump) {
    const nav::Pose2 at = Pose();
    const double centre = at.yaw_rad + bump.switch_index * nav::kBumpSwitchSpacing_rad;
    const double reach = setup.robot_radius_m + options.contacts.bump_offset_m;
    const int n = options.contacts.bump_arc_points;
    const double span = options.contacts.bump_arc_fraction * nav::kBumpSwitchSpacing_rad;
    for (int i = 0; i < n; ++i) {
      const double angle = centre + (n == 1 ? 0.0 : span * (double(i) / (n - 1) - 0.5));
      const Eigen::Vector2d contact(at.x_m + reach * std::cos(angle),
                                    at.y_m + reach * std::sin(angle));
      AddContact(contact);
      bumps_W.push_back(contact);
      floor_map.MarkBump(contact);
      enclosure_map.MarkBump(contact);
    }
  }

  void AddContact(const Eigen::Vector2d& p_W) {
    const std::int64_t key =
        (static_cast<std::int64_t>(std::lround(p_W.x() / options.contacts.cell_m)) << 32) ^
        (std::lround(p_W.y() / options.contacts.cell_m) & 0xffffffff);
    if (memory_cells.insert(key).second) memory_W.push_back(p_W);
  }

  // Blocks the planning-grid cells whose floor point lies within the robot's radius plus
  // leg_clearance_m of where a bump switch closed: an obstacle the views missed (a low one,
  // seen too small to grow) must not be driven into again.
  void BlockBumps(cv::Mat& grid, const nav::Pose2& pose1) const {
    if (bumps_W.empty()) return;
    const double r = setup.robot_radius_m + options.leg_clearance_m;
    const Eigen::Isometry3d X_WB = nav::RobotInWorld(pose1);
    for (int y = 0; y < grid.rows; ++y) {
      double* row = grid.ptr<double>(y);
      for (int x = 0; x < grid.cols; ++x) {
        if (row[x] < nav::kBlockedConductivity) continue;
        const std::optional<Eigen::Vector2d> p_B = CellToFloor_B({x, y});
        if (!p_B) continue;
        const Eigen::Vector2d p_W = (X_WB * Eigen::Vector3d(p_B->x(), p_B->y(), 0.0)).head<2>();
        for (const Eigen::Vector2d& q : bumps_W) {
          if ((q - p_W).squaredNorm() < r * r) {
            row[x] = 0.0;
            break;
          }
        }
      }
    }
  }

  // Drops the remembered contacts the robot's disc has just swept from a to b without a bump:
  // nothing stands there (a contact within contacts.swept_margin_m of the disc's edge is kept).
  void Forget(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const double r = setup.robot_radius_m - options.contacts.swept_margin_m;
    std::erase_if(memory_W,
                  [&](const Eigen::Vector2d& q) { return SegmentDistance2(a, b, q) < r * r; });
  }

  // Whether the robot's disc can drive the straight leg a → b (W) without coming within its
  // radius plus clearance_m of one of `contacts` it is not that close to already.
  bool LegClearOf(const std::vector<Eigen::Vector2d>& contacts, const Eigen::Vector2d& a,
                  const Eigen::Vector2d& b, double clearance_m) const {
    const double r = setup.robot_radius_m + clearance_m;
    for (const Eigen::Vector2d& q : contacts) {
      const double closest2 = SegmentDistance2(a, b, q);
      // Too close, and closer than the robot already is (a leg that moves away is fine).
      if (closest2 < r * r && closest2 < (q - a).squaredNorm() - kLegApproachTol_m2) return false;
    }
    return true;
  }

  // LegClearOf the remembered contacts with leg_clearance_m.
  bool LegClear(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    return LegClearOf(memory_W, a, b, options.leg_clearance_m);
  }

  // Sets last_view_W to this view's obstacle contacts: in every second column, the lowest pixel
  // of the lowest run of contacts.low_run_px obstacle pixels whose base is in view (a run that
  // starts at the searched rows' bottom edge is the image border cutting an obstacle, or the
  // map's border band: the search goes on above it), mapped to the floor (eq. 2.3) within
  // plan_range_m. The next cycle's first leg crosses floor below its image, which this view
  // saw: a low obstacle there (a marker) shows as a blob too short for the contact memory.
  void LastViewContacts(const CycleRecord& record, const nav::Pose2& pose1) {
    last_view_W.clear();
    const cv::Mat& o = record.basic_obstacles;
    if (o.empty()) return;
    const Eigen::Isometry3d X_WC = nav::RobotInWorld(pose1) * setup.X_BC;
    const auto obstacle = [&](int l, int k) { return IsObstacle(o.at<float>(l, k)); };
    const int first_row = o.rows - 1 - options.contacts.border_rows_px;
    for (int k = 0; k < o.cols; k += 2) {
      int run = 0;
      for (int l = first_row; l >= 0; --l) {
        run = obstacle(l, k) ? run + 1 : 0;
        if (run < options.contacts.low_run_px) continue;
        const int bottom = l + options.contacts.low_run_px - 1;
        if (bottom == first_row) {
          while (l > 0 && obstacle(l - 1, k)) --l;
          run = 0;
          continue;
        }
        if (const auto p = FloorPoint_W(X_WC, k, bottom, options.plan_range_m)) {
          last_view_W.push_back(*p);
        }
        break;
      }
    }
  }

  // Whether something stands in front of the goal in view one: the depth measured around the
  // goal's cell is well short of the goal's own depth (unknown depth is no evidence).
  bool Occluded(const CycleRecord& record, const Eigen::Vector2d& goal_B,
                nav::GridCell cell) const {
    const Eigen::Vector3d X_C = setup.X_BC.inverse() * Eigen::Vector3d(goal_B.x(), goal_B.y(), 0.0);
    const int f = options.plan_downsample;
    std::vector<float> depths;
    for (int l = (cell.y - 1) * f; l < (cell.y + 2) * f; ++l) {
      for (int k = (cell.x - 1) * f; k < (cell.x + 2) * f; ++k) {
        if (l < 0 || k < 0 || l >= record.depth.depth_m.rows || k >= record.depth.depth_m.cols) {
          continue;
        }
        const float z = record.depth.depth_m.at<float>(l, k);
        if (z != nav::kInvalidDepth_m) depths.push_back(z);
      }
    }
    if (depths.empty()) return false;
    std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
    return depths[depths.size() / 2] < options.occlusion_depth_fraction * X_C.z();
  }

  // The plan-grid cell seeing the floor point p_B, clamped into the grid; also whether it was
  // inside the image (in front of the camera, within the frame).
  std::pair<nav::GridCell, bool> FloorToCell(const Eigen::Vector2d& p_B,
                                             const cv::Size& grid) const {
    const nav::PinholeCamera& model = camera.model();
    const Eigen::Vector3d X_C = setup.X_BC.inverse() * Eigen::Vector3d(p_B.x(), p_B.y(), 0.0);
    double k = model.c_x_px(), l = model.height_px() - 1.0;
    bool inside = false;
    if (X_C.z() > 1e-6) {
      k = model.alpha_x_px() * X_C.x() / X_C.z() + model.c_x_px();
      l = model.alpha_y_px() * X_C.y() / X_C.z() + model.c_y_px();
      inside = k >= 0 && l >= 0 && k <= model.width_px() - 1.0 && l <= model.height_px() - 1.0;
    }
    const int f = options.plan_downsample;
    const int x = std::clamp(static_cast<int>(std::lround((k + 0.5) / f - 0.5)), 0, grid.width - 1);
    const int y =
        std::clamp(static_cast<int>(std::lround((l + 0.5) / f - 0.5)), 0, grid.height - 1);
    return {{x, y}, inside};
  }

  // A frame fit to be a view (JudgeFrame): captured after the last motion ended, when the
  // camera's and the robot's clocks compare, and for the second view after the first. Stale
  // frames are grabbed past, up to fresh_frame_grabs in all; then a kTimeout naming the times.
  GrabResult GrabView(std::optional<double> first_view_s) {
    const std::optional<double> motion_end_s =
        camera.clock() == robot.clock() ? last_motion_end_s : std::nullopt;
    GrabResult g;
    FrameFreshness freshness = FrameFreshness::kFresh;
    for (int attempt = 0; attempt < options.fresh_frame_grabs; ++attempt) {
      g = camera.Grab();
      if (!g.status.ok()) return g;
      freshness = JudgeFrame(g.frame.timestamp_s, motion_end_s, first_view_s);
      if (freshness == FrameFreshness::kFresh) return g;
    }
    char text[240];
    std::snprintf(text, sizeof text,
                  "no fresh frame: %d frames in a row were stale, the newest captured at t = %.3f "
                  "s %s (t = %.3f s, %s clock)",
                  options.fresh_frame_grabs, g.frame.timestamp_s,
                  freshness == FrameFreshness::kBeforeMotionEnd ? "before the last motion ended"
                                                                : "not after the first view",
                  freshness == FrameFreshness::kBeforeMotionEnd ? motion_end_s.value_or(0.0)
                                                                : first_view_s.value_or(0.0),
                  ToString(camera.clock()));
    return {{HalError::kTimeout, text}, {}};
  }

  NavigationResult Run(const Eigen::Vector2d& goal_W,
                       const std::function<void(const CycleRecord&)>& on_cycle) {
    NavigationResult result;
    int no_path_streak = 0;
    double best_goal_distance_m = std::numeric_limits<double>::infinity();
    int last_progress_cycle = 0;
    auto finish = [&](NavigationOutcome outcome, int cycles) {
      if (stopped() && outcome != NavigationOutcome::kGoalReached) {
        outcome = NavigationOutcome::kStopped;
      }
      // A fault or a stop leaves the robot halted, whatever the HAL said.
      if (outcome == NavigationOutcome::kFault || outcome == NavigationOutcome::kStopped) {
        const Clock::time_point noticed = Clock::now();
        result.halt_status = robot.Halt();
        result.halt_latency_s = std::chrono::duration<double>(Clock::now() - noticed).count();
      }
      result.outcome = outcome;
      result.cycles = cycles;
      result.bumps = bumps;
      result.final_pose_W = Pose();
      return result;
    };
    for (int cycle = 0; cycle < options.max_cycles; ++cycle) {
      if (stopped()) return finish(NavigationOutcome::kStopped, cycle);
      CycleRecord record;
      record.index = cycle;
      record.odometry_start_W = robot.odometry_pose();
      record.pose_start_W = Pose();
      if (WorldToBase(record.pose_start_W, goal_W).norm() <= options.goal_radius_m) {
        return finish(NavigationOutcome::kGoalReached, cycle);
      }
      auto emit = [&] {
        if (on_cycle) on_cycle(record);
      };
      // Progress: the run is stalled after memory_stall_cycles cycles that came no
      // memory_progress_m nearer the goal than it has ever been.
      const double goal_distance_m = WorldToBase(record.pose_start_W, goal_W).norm();
      if (goal_distance_m < best_goal_distance_m - options.memory_progress_m) {
        best_goal_distance_m = goal_distance_m;
        last_progress_cycle = cycle;
      }
      const bool stalled = cycle - last_progress_cycle >= options.memory_stall_cycles;
      // The floor memory: where to aim when stalled, and whether the goal is enclosed.
      const MemoryVerdict memory = AimFromMemory(record.pose_start_W, goal_W, stalled, record);
      if (EnclosedLongEnough(memory)) {
        record.kind = CycleKind::kNoPath;
        emit();
        return finish(NavigationOutcome::kNoPath, cycle + 1);
      }
      const Eigen::Vector2d aim_W = record.aim_W;
      const Eigen::Vector2d goal_B = WorldToBase(record.pose_start_W, aim_W);
      auto fail = [&](const MotionResult& m) {
        record.kind = CycleKind::kMotionFailed;
        emit();
        if (m.outcome == MotionOutcome::kFault) {
          result.status = m.status;
          return true;
        }
        return false;
      };

      const double bearing = std::atan2(goal_B.y(), goal_B.x());
      searching = search_pending;
      search_pending = false;
      if (!searching) search_turns = 0;
      // A search that has turned a full circle without finding a way out: nothing conducts.
      if (search_turns * options.search_turn_rad >= 2.0 * M_PI) {
        record.kind = CycleKind::kNoPath;
        emit();
        return finish(NavigationOutcome::kNoPath, cycle + 1);
      }
      // While searching the robot looks where it turned; it turns back toward the goal only
      // when it plans again.
      if (!searching && std::abs(bearing) > options.max_goal_bearing_rad) {
        record.kind = CycleKind::kTurnToGoal;
        record.commands = {{nav::MotionCommand::Kind::kRotate, bearing}};
        const MotionResult m = Drive(record.commands.front(), record);
        record.commands_driven = 1;
        if (m.outcome == MotionOutcome::kFault || m.outcome == MotionOutcome::kTimeout) {
          if (fail(m)) return finish(NavigationOutcome::kFault, cycle + 1);
          continue;
        }
        emit();
        continue;
      }

      // Image one, the baseline move, image two.
      Clock::time_point t = Clock::now();
      const double baseline_m = ChooseBaseline(record);
      GrabResult g1 = GrabView(std::nullopt);
      if (!g1.status.ok()) {
        result.status = g1.status;
        emit();
        return finish(NavigationOutcome::kFault, cycle + 1);
      }
      record.frame1 = g1.frame;
      const nav::Pose2 pose1 = Pose();
      estimate.Begin(robot.odometry_pose());
      const nav::MotionCommand baseline[] = {
          {nav::MotionCommand::Kind::kRotate, side * M_PI / 2.0},
          {nav::MotionCommand::Kind::kTranslate, baseline_m},
          {nav::MotionCommand::Kind::kRotate, -side * M_PI / 2.0}};
      side = -side;
      for (int step = 0; step < 3; ++step) {
        const MotionResult m = Drive(baseline[step], record);
        if (m.outcome == MotionOutcome::kDone) continue;
        if (fail(m)) return finish(NavigationOutcome::kFault, cycle + 1);
        if (m.outcome == MotionOutcome::kBumped) {
          // No room to the side here: face the way the robot came and back off along it.
          if (step >= 1) Drive({nav::MotionCommand::Kind::kRotate, baseline[2].value}, record);
          Drive({nav::MotionCommand::Kind::kTranslate, -options.retreat_m}, record);
        }
        break;
      }
      if (record.kind == CycleKind::kMotionFailed) continue;
      GrabResult g2 = GrabView(g1.frame.timestamp_s);
      if (!g2.status.ok()) {
        result.status = g2.status;
        emit();
        return finish(NavigationOutcome::kFault, cycle + 1);
      }
      record.frame2 = g2.frame;
      const nav::Pose2 pose2 = Pose();
      record.stage_ms["capture"] = MillisecondsSince(t);

      const nav::PinholeCamera& model = camera.model();
      const Eigen::Isometry3d X_WC1 = nav::RobotInWorld(pose1) * setup.X_BC;
      const Eigen::Isometry3d X_WC2 = nav::RobotInWorld(pose2) * setup.X_BC;
      record.X_C2C1_odometry = X_WC2.inverse() * X_WC1;

      PerceivePair(model, floor_C, options, flow, enlarger, record);
      if (record.motion.refined) {
        record.pose_fusion = estimate.FuseIncrement(
            robot.odometry_pose(), RobotMotionOfCamera(record.motion.X_C2C1, setup.X_BC),
            options.pose_correction.visual_translation_sigma_m,
            options.pose_correction.visual_rotation_sigma_rad);
      }

      // Source and goal cells. Plans are made in view one's robot frame B1.
      t = Clock::now();
      const cv::Size grid = record.plan_grid.size();
      Remember(record, pose1, record.motion.refined);
      BlockBumps(record.plan_grid, pose1);
      const nav::Pose2 here = Pose();
      const Eigen::Vector2d here_W(here.x_m, here.y_m);
      // The new view may complete the enclosure: say so now rather than drive this cycle's plan.
      if (EnclosedLongEnough(EnclosureVerdict(enclosure_map, here_W, goal_W))) {
        record.kind = CycleKind::kNoPath;
        record.stage_ms["plan"] = MillisecondsSince(t);
        emit();
        return finish(NavigationOutcome::kNoPath, cycle + 1);
      }
      // The first leg's clearance from remembered contacts; the tight try takes off the margin's
      // difference too.
      double leg_clearance_m = options.leg_clearance_m;
      const auto find_source = [&] {
        return SourceCell(
            record.plan_grid, options.source_band, options.source_width, [&](nav::GridCell c) {
              // Known free floor only: unknown cells conduct too, but a source under an
              // unseen obstacle face would start the path inside it.
              if (record.plan_grid.at<double>(c.y, c.x) < options.source_min_conductivity) {
                return false;
              }
              const std::optional<Eigen::Vector2d> p_B1 = CellToFloor_B(c);
              if (!p_B1) return false;
              const Eigen::Vector3d p_W =
                  nav::RobotInWorld(pose1) * Eigen::Vector3d(p_B1->x(), p_B1->y(), 0);
              return LegClearOf(memory_W, here_W, p_W.head<2>(), leg_clearance_m) &&
                     LegClearOf(last_view_W, here_W, p_W.head<2>(), leg_clearance_m);
            });
      };
      const Eigen::Vector2d goal_B1 = WorldToBase(pose1, aim_W);
      const double goal_distance = goal_B1.norm();
      const auto [goal_cell, goal_in_view] = FloorToCell(goal_B1, grid);
      record.goal_is_final = record.aim_is_goal && goal_in_view &&
                             goal_distance <= options.look_ahead_m &&
                             !Occluded(record, goal_B1, goal_cell);
      nav::GridCell target = goal_cell;
      if (!record.goal_is_final) {
        const Eigen::Vector2d ahead =
            goal_B1.normalized() * std::min(goal_distance, options.look_ahead_m);
        target = FloorToCell(ahead, grid).first;
      }
      // Stand-in goals: the reachable cell whose floor point is nearest the goal itself (so an
      // obstacle in the way is passed at its side, not faced).
      const auto toward_goal = [&](nav::GridCell c) {
        const std::optional<Eigen::Vector2d> p = CellToFloor_B(c);
        return p ? (*p - goal_B1).squaredNorm() : std::numeric_limits<double>::infinity();
      };
      // The source and the plan on the record's grid: to the final goal, or to the stand-in
      // goal when the goal is not final or cannot be reached.
      struct Attempt {
        std::optional<nav::GridCell> source;
        nav::PlanResult first;  ///< to the final goal, or to the stand-in
        nav::PlanResult plan;   ///< the one to drive
        bool final_failed = false;
      };
      const auto attempt = [&] {
        Attempt a;
        a.source = find_source();
        if (!a.source) return a;
        record.source = *a.source;
        record.goal = record.goal_is_final
                          ? target
                          : *NearestReachable(record.plan_grid, record.source, toward_goal);
        a.first = planner->Plan(record.plan_grid, record.source, record.goal);
        a.plan = a.first;
        if (a.first.status != nav::PlanStatus::kOk && record.goal_is_final) {
          a.final_failed = true;
          record.goal = *NearestReachable(record.plan_grid, record.source, toward_goal);
          a.plan = planner->Plan(record.plan_grid, record.source, record.goal);
        }
        return a;
      };
      const auto drivable = [&](const Attempt& a) {
        return a.source && a.plan.status == nav::PlanStatus::kOk && !(record.goal == record.source);
      };
      Attempt a = attempt();
      if (!drivable(a) && options.tight_clearance_margin_m < options.clearance_margin_m) {
        // A gap narrower than twice the radius plus clearance_margin_m: try the tight margin.
        record.stage_ms["plan"] += MillisecondsSince(t);
        if (!tight_enlarger) {
          tight_enlarger.emplace(model, floor_C,
                                 setup.robot_radius_m + options.tight_clearance_margin_m,
                                 options.enlargement);
        }
        EnlargeAndGrid(model, floor_C, options, *tight_enlarger, record);
        t = Clock::now();
        BlockBumps(record.plan_grid, pose1);
        record.tight_clearance = true;
        leg_clearance_m =
            std::max(0.0, options.leg_clearance_m -
                              (options.clearance_margin_m - options.tight_clearance_margin_m));
        a = attempt();
      }
      LastViewContacts(record, pose1);
      if (!a.source) {
        record.stage_ms["plan"] += MillisecondsSince(t);
        if (!SearchTurn(record)) {
          result.status = record_status;
          emit();
          return finish(NavigationOutcome::kFault, cycle + 1);
        }
        emit();
        continue;
      }
      if (a.final_failed) {
        // The visible goal cannot be reached from here: say so when it persists and the floor
        // memory, which has more than this view, shows no way either (a view's false alarms
        // on the far floor can wall a goal in); meanwhile go as near as this view allows.
        if (++no_path_streak >= options.no_path_cycles && memory != MemoryVerdict::kWay) {
          record.plan = a.first;
          record.goal = target;
          record.kind = CycleKind::kNoPath;
          record.stage_ms["plan"] += MillisecondsSince(t);
          emit();
          return finish(NavigationOutcome::kNoPath, cycle + 1);
        }
      } else if (a.first.status == nav::PlanStatus::kOk) {
        no_path_streak = 0;
      }
      const nav::PlanResult& plan = a.plan;
      record.plan = plan;
      record.stage_ms["plan"] += MillisecondsSince(t);
      if (!drivable(a)) {
        if (!SearchTurn(record)) {
          result.status = record_status;
          emit();
          return finish(NavigationOutcome::kFault, cycle + 1);
        }
        emit();
        continue;
      }

      // Turning points → floor (eq. 2.3) → W; the real goal replaces the last one when final.
      for (const nav::GridCell& c : plan.turning_points) {
        const std::optional<Eigen::Vector2d> p_B1 = CellToFloor_B(c);
        if (!p_B1) continue;
        const Eigen::Vector3d p_W =
            nav::RobotInWorld(pose1) * Eigen::Vector3d(p_B1->x(), p_B1->y(), 0);
        record.waypoints_W.emplace_back(p_W.x(), p_W.y());
      }
      record.commands = WaypointCommands(Pose(), record.waypoints_W);
      double total_m = 0.0;
      for (const nav::MotionCommand& c : record.commands) {
        if (c.kind == nav::MotionCommand::Kind::kTranslate) total_m += c.value;
      }
      // A stand-in goal (the nearest reachable cell to where the robot wants to go) lies on an
      // obstacle's enlarged edge: stop short of it.
      const bool stand_in = !(record.goal_is_final && record.goal == target);
      const double plan_m =
          stand_in ? std::max(0.0, total_m - options.stand_in_backoff_m) : total_m;
      const double budget_m = plan_m <= options.max_drive_per_cycle_m + options.finish_drive_m
                                  ? plan_m
                                  : options.max_drive_per_cycle_m;
      double driven_m = 0.0;
      for (const nav::MotionCommand& planned : record.commands) {
        nav::MotionCommand c = planned;
        if (c.kind == nav::MotionCommand::Kind::kTranslate) {
          c.value = std::min(c.value, budget_m - driven_m);
          if (c.value <= 1e-6) break;
          driven_m += c.value;
        }
        const MotionResult m = Drive(c, record);
        ++record.commands_driven;
        if (m.outcome == MotionOutcome::kFault) {
          result.status = m.status;
          record.kind = CycleKind::kMotionFailed;
          emit();
          return finish(NavigationOutcome::kFault, cycle + 1);
        }
        if (m.outcome != MotionOutcome::kDone) break;
      }
      emit();
    }
    const bool reached = WorldToBase(Pose(), goal_W).norm() <= options.goal_radius_m;
    return finish(reached ? NavigationOutcome::kGoalReached : NavigationOutcome::kCycleBudget,
                  options.max_cycles);
  }
};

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
