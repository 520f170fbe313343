#include "robot/navigator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <unordered_set>

#include "nav/astar_planner.h"
#include "nav/dynamic_field_planner.h"
#include "nav/floor_plane.h"
#include "nav/flow_prior.h"
#include "nav/harmonic_planner.h"
#include "nav/potential_field_planner.h"
#include "sim/camera_mount.h"

namespace fbn::robot {
namespace {

using Clock = std::chrono::steady_clock;

/// Cell of the obstacle memory's de-duplication grid, metres.
constexpr double kMemoryCell_m = 0.02;
/// An obstacle's contact is the lowest pixel of a vertical run of this many obstacle pixels.
constexpr int kMemoryMinRun_px = 8;
/// Squared distance a leg may come nearer a contact already within reach before it counts as
/// approaching it, m².
constexpr double kLegApproachTol_m2 = 1e-6;
/// Bump switches sit every 60° counter-clockwise from the front (docs/simulator.md).
constexpr double kBumpSwitchSpacing_rad = M_PI / 3.0;
/// A bump's contact is remembered this far outside the robot's edge, metres.
constexpr double kBumpContactOffset_m = 0.01;
/// A swept disc clears remembered contacts this far inside its edge, metres.
constexpr double kSweptMargin_m = 0.02;
/// Rows at the image's bottom edge not searched (the derivatives' border).
constexpr int kMemoryBorder_px = 3;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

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
  for (int y = 0; y < rho.rows; ++y) {
    const double* in = rho.ptr<double>(y);
    double* o = out.ptr<double>(y / factor);
    for (int x = 0; x < rho.cols; ++x) o[x / factor] = std::min(o[x / factor], in[x]);
  }
  return out;
}

// The conducting cell of `source`'s 8-connected region (no corner cutting) of least d2 (a squared
// distance to where the robot wants to go); nullopt when the source does not conduct.
std::optional<nav::GridCell> NearestReachable(const cv::Mat& grid, nav::GridCell source,
                                              const std::function<double(nav::GridCell)>& d2) {
  if (!nav::IsConducting(grid, source)) return std::nullopt;
  cv::Mat seen(grid.size(), CV_8UC1, cv::Scalar(0));
  std::deque<nav::GridCell> queue{source};
  seen.at<std::uint8_t>(source.y, source.x) = 1;
  nav::GridCell best = source;
  double best_d2 = d2(source);
  while (!queue.empty()) {
    const nav::GridCell c = queue.front();
    queue.pop_front();
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const nav::GridCell n{c.x + dx, c.y + dy};
        if ((dx == 0 && dy == 0) || !nav::IsConducting(grid, n)) continue;
        if (seen.at<std::uint8_t>(n.y, n.x) || !nav::IsValidStep(grid, c, n)) continue;
        seen.at<std::uint8_t>(n.y, n.x) = 1;
        queue.push_back(n);
        if (d2(n) < best_d2) {
          best_d2 = d2(n);
          best = n;
        }
      }
    }
  }
  return best;
}

template <typename Options>
void AppendProblems(std::ostringstream& out, const std::string& prefix, const Options& options) {
  std::istringstream lines(options.Problems());
  for (std::string line; std::getline(lines, line);) out << prefix << line << "\n";
}

// The source: the conducting cell nearest the bottom middle within the band of the grid's
// bottom rows and middle columns (fractions of the grid's height and width).
// Squared distance of q from the segment a–b.
double SegmentDistance2(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                        const Eigen::Vector2d& q) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - q).squaredNorm();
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
  }
  return "?";
}

std::string NavigatorOptions::Problems() const {
  std::ostringstream p;
  auto positive = [&](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) p << name << " must be finite and > 0, is " << v << "\n";
  };
  positive(baseline_m, "baseline_m");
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
  if (!MakePlannerByName(planner)) {
    p << "planner must be df, potential, harmonic or astar, is \"" << planner << "\"\n";
  }
  AppendProblems(p, "flow.", flow);
  AppendProblems(p, "floor_motion.", floor_motion);
  AppendProblems(p, "depth.", depth);
  AppendProblems(p, "obstacles.", obstacles);
  AppendProblems(p, "enlargement.", enlargement);
  AppendProblems(p, "rcm.", rcm);
  return p.str();
}

void NavigatorOptions::Validate() const {
  const std::string problems = Problems();
  if (!problems.empty()) throw std::invalid_argument("bad NavigatorOptions:\n" + problems);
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
    const double turn = WrapAngle(std::atan2(leg.y(), leg.x()) - heading);
    if (std::abs(turn) > 1e-9) commands.push_back({nav::MotionCommand::Kind::kRotate, turn});
    commands.push_back({nav::MotionCommand::Kind::kTranslate, length});
    heading += turn;
    at = w;
  }
  return commands;
}

void PerceivePair(const nav::PinholeCamera& model, const nav::FloorPlane& floor_C,
                  const NavigatorOptions& options, nav::LkHsFlow& flow,
                  nav::ObstacleEnlarger& enlarger, CycleRecord& record) {
  Clock::time_point t = Clock::now();
  record.prior_flow = nav::FloorPriorFlow(model, floor_C, record.X_C2C1_odometry);
  record.flow = flow.Compute(record.frame1.image, record.frame2.image, &record.prior_flow);
  record.stage_ms["flow"] = MillisecondsSince(t);

  t = Clock::now();
  record.motion = nav::RefineMotionOnFloor(record.flow, model, floor_C, record.X_C2C1_odometry,
                                           options.floor_motion);
  record.depth = nav::DepthFromFlow(record.flow, record.frame1.image, model, record.motion.X_C2C1,
                                    options.depth);
  record.stage_ms["depth"] = MillisecondsSince(t);

  t = Clock::now();
  record.basic_obstacles =
      nav::BasicObstacleMap(record.depth.depth_m, model, floor_C, options.obstacles);
  record.stage_ms["obstacles"] = MillisecondsSince(t);
  t = Clock::now();
  record.enlarged_obstacles = enlarger.Enlarge(record.basic_obstacles);
  record.stage_ms["enlargement"] = MillisecondsSince(t);
  t = Clock::now();
  record.conductivity = nav::RelativeConductivityMap(record.enlarged_obstacles, options.rcm);
  record.plan_grid = MinPool(record.conductivity, options.plan_downsample);
  BlockBeyondRange(record.plan_grid, model, floor_C, options.plan_downsample, options.plan_range_m);
  record.stage_ms["rcm"] = MillisecondsSince(t);
}

struct Navigator::Impl {
  Camera& camera;
  Robot& robot;
  NavigatorSetup setup;
  NavigatorOptions options;
  nav::LkHsFlow flow;
  std::unique_ptr<nav::Planner> planner;
  nav::FloorPlane floor_C;  ///< the floor z = 0 of B seen from C (the mount is rigid)
  /// By the robot's radius plus clearance_margin_m: the sweeps are fixed by the rigid mount.
  nav::ObstacleEnlarger enlarger;
  std::vector<std::optional<Eigen::Vector2d>> cell_floor_B;  ///< TabulateCellFloor
  int plan_cols = 0;
  int bumps = 0;
  int side = 1;                 ///< the next baseline move's direction: +1 left, −1 right
  bool searching = false;       ///< the last cycle was a search turn
  bool search_pending = false;  ///< this cycle turned to search
  int search_sign = 1;          ///< the way the current search turns
  int search_turns = 0;         ///< turns of the current search
  /// Floor contacts of the obstacles seen so far, odometry W (one per kMemoryCell_m cell).
  std::vector<Eigen::Vector2d> memory_W;
  std::unordered_set<std::int64_t> memory_cells;
  /// Where bump switches closed, odometry W.
  std::vector<Eigen::Vector2d> bumps_W;
  HalStatus record_status;  ///< the fault of the last failed motion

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
        options(o),
        flow(o.flow),
        planner(MakePlannerByName(o.planner)),
        floor_C(nav::FloorPlane::FromCameraPose(s.X_BC)),
        enlarger(c.model(), floor_C, s.robot_radius_m + o.clearance_margin_m, o.enlargement) {
    TabulateCellFloor();
  }

  // Starts a motion and waits for it; counts bumps; backs off after one.
  MotionResult Drive(const nav::MotionCommand& command, CycleRecord& record) {
    const HalStatus started = command.kind == nav::MotionCommand::Kind::kRotate
                                  ? robot.RotateRelative(command.value)
                                  : robot.TranslateRelative(command.value);
    if (!started.ok()) return {MotionOutcome::kFault, std::nullopt, started};
    const nav::Pose2 before = robot.odometry_pose();
    MotionResult result = robot.WaitUntilIdle(options.motion_timeout_s);
    if (result.outcome == MotionOutcome::kDone) {
      const nav::Pose2 after = robot.odometry_pose();
      Forget({before.x_m, before.y_m}, {after.x_m, after.y_m});
    }
    if (result.outcome == MotionOutcome::kBumped) {
      ++bumps;
      record.bump = result.bump;
      if (result.bump) RememberBump(*result.bump);
      if (command.kind == nav::MotionCommand::Kind::kTranslate && options.retreat_m > 0.0) {
        const double back = command.value > 0.0 ? -options.retreat_m : options.retreat_m;
        if (robot.TranslateRelative(back).ok()) robot.WaitUntilIdle(options.motion_timeout_s);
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

  // Adds the floor contacts of this cycle's obstacles to the memory: in every second column,
  // the lowest pixel of the lowest run of kMemoryMinRun_px obstacle pixels (specks of noise are
  // not obstacles), above a border of kMemoryBorder_px, mapped to the floor (eq. 2.3) and W.
  void Remember(const CycleRecord& record, const nav::Pose2& pose1) {
    const nav::PinholeCamera& model = camera.model();
    const cv::Mat& o = record.basic_obstacles;
    const Eigen::Isometry3d X_WC = sim::RobotInWorld(pose1) * setup.X_BC;
    for (int k = 0; k < o.cols; k += 2) {
      int run = 0;
      for (int l = o.rows - 1 - kMemoryBorder_px; l >= 0; --l) {
        const float v = o.at<float>(l, k);
        run = std::isfinite(v) && v >= nav::kDefaultObstacleThreshold ? run + 1 : 0;
        if (run < kMemoryMinRun_px) continue;
        const int contact_l = l + kMemoryMinRun_px - 1;  // the run's lowest pixel
        const Eigen::Vector3d p = model.Normalized(k, contact_l);
        const double z = floor_C.Depth(p);
        if (z != nav::kInvalidDepth_m && z <= options.plan_range_m) {
          AddContact((X_WC * (z * p)).head<2>());
        }
        break;
      }
    }
  }

  // The side of the next baseline move: the preferred one (alternating) if its sideways leg
  // keeps clear of the remembered contacts, else the other; with neither clear the robot first
  // backs off retreat_m along its heading (the way it came).
  void ChooseBaselineSide(CycleRecord& record) {
    const nav::Pose2 at = robot.odometry_pose();
    const Eigen::Vector2d here(at.x_m, at.y_m);
    auto clear = [&](int s) {
      const double a = at.yaw_rad + s * M_PI / 2.0;
      return LegClear(here, here + options.baseline_m * Eigen::Vector2d(std::cos(a), std::sin(a)));
    };
    if (clear(side)) return;
    if (clear(-side)) {
      side = -side;
      return;
    }
    Drive({nav::MotionCommand::Kind::kTranslate, -options.retreat_m}, record);
  }

  // A closed bump switch is an obstacle touching the robot's edge in that switch's direction.
  void RememberBump(const BumpReport& bump) {
    const nav::Pose2 at = robot.odometry_pose();
    const double angle = at.yaw_rad + bump.switch_index * kBumpSwitchSpacing_rad;
    const double reach = setup.robot_radius_m + kBumpContactOffset_m;
    const Eigen::Vector2d contact(at.x_m + reach * std::cos(angle),
                                  at.y_m + reach * std::sin(angle));
    AddContact(contact);
    bumps_W.push_back(contact);
  }

  void AddContact(const Eigen::Vector2d& p_W) {
    const std::int64_t key =
        (static_cast<std::int64_t>(std::lround(p_W.x() / kMemoryCell_m)) << 32) ^
        (std::lround(p_W.y() / kMemoryCell_m) & 0xffffffff);
    if (memory_cells.insert(key).second) memory_W.push_back(p_W);
  }

  // Blocks the planning-grid cells whose floor point lies within the robot's radius plus
  // leg_clearance_m of where a bump switch closed: an obstacle the views missed (a low one,
  // seen too small to grow) must not be driven into again.
  void BlockBumps(cv::Mat& grid, const nav::Pose2& pose1) const {
    if (bumps_W.empty()) return;
    const double r = setup.robot_radius_m + options.leg_clearance_m;
    const Eigen::Isometry3d X_WB = sim::RobotInWorld(pose1);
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
  // nothing stands there (a contact within kSweptMargin_m of the disc's edge is kept).
  void Forget(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const double r = setup.robot_radius_m - kSweptMargin_m;
    std::erase_if(memory_W,
                  [&](const Eigen::Vector2d& q) { return SegmentDistance2(a, b, q) < r * r; });
  }

  // Whether the robot's disc can drive the straight leg a → b (W) without coming within its
  // radius (plus leg_clearance_m) of a remembered obstacle contact it is not that close to
  // already.
  bool LegClear(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    const double r = setup.robot_radius_m + options.leg_clearance_m;
    for (const Eigen::Vector2d& q : memory_W) {
      const double closest2 = SegmentDistance2(a, b, q);
      // Too close, and closer than the robot already is (a leg that moves away is fine).
      if (closest2 < r * r && closest2 < (q - a).squaredNorm() - kLegApproachTol_m2) return false;
    }
    return true;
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

  NavigationResult Run(const Eigen::Vector2d& goal_W,
                       const std::function<void(const CycleRecord&)>& on_cycle) {
    NavigationResult result;
    int no_path_streak = 0;
    auto finish = [&](NavigationOutcome outcome, int cycles) {
      result.outcome = outcome;
      result.cycles = cycles;
      result.bumps = bumps;
      return result;
    };
    for (int cycle = 0; cycle < options.max_cycles; ++cycle) {
      CycleRecord record;
      record.index = cycle;
      record.odometry_start_W = robot.odometry_pose();
      const Eigen::Vector2d goal_B = WorldToBase(record.odometry_start_W, goal_W);
      if (goal_B.norm() <= options.goal_radius_m) {
        return finish(NavigationOutcome::kGoalReached, cycle);
      }
      auto emit = [&] {
        if (on_cycle) on_cycle(record);
      };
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
      ChooseBaselineSide(record);
      GrabResult g1 = camera.Grab();
      if (!g1.status.ok()) {
        result.status = g1.status;
        emit();
        return finish(NavigationOutcome::kFault, cycle + 1);
      }
      record.frame1 = g1.frame;
      const nav::Pose2 pose1 = robot.odometry_pose();
      const nav::MotionCommand baseline[] = {
          {nav::MotionCommand::Kind::kRotate, side * M_PI / 2.0},
          {nav::MotionCommand::Kind::kTranslate, options.baseline_m},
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
      GrabResult g2 = camera.Grab();
      if (!g2.status.ok()) {
        result.status = g2.status;
        emit();
        return finish(NavigationOutcome::kFault, cycle + 1);
      }
      record.frame2 = g2.frame;
      const nav::Pose2 pose2 = robot.odometry_pose();
      record.stage_ms["capture"] = MillisecondsSince(t);

      const nav::PinholeCamera& model = camera.model();
      const Eigen::Isometry3d X_WC1 = sim::RobotInWorld(pose1) * setup.X_BC;
      const Eigen::Isometry3d X_WC2 = sim::RobotInWorld(pose2) * setup.X_BC;
      record.X_C2C1_odometry = X_WC2.inverse() * X_WC1;

      PerceivePair(model, floor_C, options, flow, enlarger, record);

      // Source and goal cells. Plans are made in view one's robot frame B1.
      t = Clock::now();
      const cv::Size grid = record.plan_grid.size();
      if (record.motion.refined) Remember(record, pose1);
      BlockBumps(record.plan_grid, pose1);
      const nav::Pose2 here = robot.odometry_pose();
      const std::optional<nav::GridCell> source = SourceCell(
          record.plan_grid, options.source_band, options.source_width, [&](nav::GridCell c) {
            // Known free floor only: unknown cells conduct too, but a source under an
            // unseen obstacle face would start the path inside it.
            if (record.plan_grid.at<double>(c.y, c.x) < options.source_min_conductivity) {
              return false;
            }
            const std::optional<Eigen::Vector2d> p_B1 = CellToFloor_B(c);
            if (!p_B1) return false;
            const Eigen::Vector3d p_W =
                sim::RobotInWorld(pose1) * Eigen::Vector3d(p_B1->x(), p_B1->y(), 0);
            return LegClear(Eigen::Vector2d(here.x_m, here.y_m), p_W.head<2>());
          });
      const Eigen::Vector2d goal_B1 = WorldToBase(pose1, goal_W);
      const double goal_distance = goal_B1.norm();
      const auto [goal_cell, goal_in_view] = FloorToCell(goal_B1, grid);
      record.goal_is_final = goal_in_view && goal_distance <= options.look_ahead_m &&
                             !Occluded(record, goal_B1, goal_cell);
      nav::GridCell target = goal_cell;
      if (!record.goal_is_final) {
        const Eigen::Vector2d ahead =
            goal_B1.normalized() * std::min(goal_distance, options.look_ahead_m);
        target = FloorToCell(ahead, grid).first;
      }
      if (!source) {
        record.stage_ms["plan"] = MillisecondsSince(t);
        if (!SearchTurn(record)) {
          result.status = record_status;
          emit();
          return finish(NavigationOutcome::kFault, cycle + 1);
        }
        emit();
        continue;
      }
      record.source = *source;
      // Stand-in goals: the reachable cell whose floor point is nearest the goal itself (so an
      // obstacle in the way is passed at its side, not faced).
      const auto toward_goal = [&](nav::GridCell c) {
        const std::optional<Eigen::Vector2d> p = CellToFloor_B(c);
        return p ? (*p - goal_B1).squaredNorm() : std::numeric_limits<double>::infinity();
      };
      record.goal = record.goal_is_final
                        ? target
                        : *NearestReachable(record.plan_grid, record.source, toward_goal);
      nav::PlanResult plan = planner->Plan(record.plan_grid, record.source, record.goal);
      if (plan.status != nav::PlanStatus::kOk && record.goal_is_final) {
        // The visible goal cannot be reached from here: say so when it persists, meanwhile go
        // as near as this view allows.
        if (++no_path_streak >= options.no_path_cycles) {
          record.plan = plan;
          record.kind = CycleKind::kNoPath;
          record.stage_ms["plan"] = MillisecondsSince(t);
          emit();
          return finish(NavigationOutcome::kNoPath, cycle + 1);
        }
        record.goal = *NearestReachable(record.plan_grid, record.source, toward_goal);
        plan = planner->Plan(record.plan_grid, record.source, record.goal);
      } else if (plan.status == nav::PlanStatus::kOk) {
        no_path_streak = 0;
      }
      record.plan = plan;
      record.stage_ms["plan"] = MillisecondsSince(t);
      if (plan.status != nav::PlanStatus::kOk || record.goal == record.source) {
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
            sim::RobotInWorld(pose1) * Eigen::Vector3d(p_B1->x(), p_B1->y(), 0);
        record.waypoints_W.emplace_back(p_W.x(), p_W.y());
      }
      record.commands = WaypointCommands(robot.odometry_pose(), record.waypoints_W);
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
    const bool reached = WorldToBase(robot.odometry_pose(), goal_W).norm() <= options.goal_radius_m;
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
                                const std::function<void(const CycleRecord&)>& on_cycle) {
  return impl_->Run(goal_W, on_cycle);
}

}  // namespace fbn::robot
