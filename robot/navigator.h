#pragma once
/// @file
/// The FBN cycle: the navigation loop of the paper, over the HAL only.
///
/// One cycle: grab image one; the sideways baseline move (the synchronous drive cannot step
/// sideways, so: rotate +90°, translate baseline_m, rotate −90°, alternating left and right);
/// grab image two; flow (floor prior from the odometry's motion) → the motion refined on the
/// floor → depth (eq. 2.4) → basic obstacle map → enlargement for the robot's size → RCM →
/// dynamic field from the source (bottom middle of the image) to the goal's pixel → path
/// search → turning points on the floor (eq. 2.3) → rotate/translate commands, of which at most
/// max_drive_per_cycle_m are driven before the next cycle looks again.
///
/// The goal is a floor point in the odometry frame W. When it lies outside the view the robot
/// first turns toward it (a rotation in place sweeps nothing beyond the round robot's own
/// footprint); when it is beyond look_ahead_m, out of the view or hidden behind something, the
/// cycle's goal is a stand-in: the reachable cell whose floor point is nearest the goal.
/// The robot never translates without a plan, except to back off retreat_m along the way it
/// came after a bump. Outcomes are typed (NavigationOutcome); nothing here reads ground truth.
/// docs/run.md describes the whole policy (sources, search turns, obstacle memory).

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "nav/depth.h"
#include "nav/floor_motion.h"
#include "nav/floor_plane.h"
#include "nav/lk_hs_flow.h"
#include "nav/obstacle_enlargement.h"
#include "nav/obstacle_map.h"
#include "nav/path_search.h"
#include "nav/planner.h"
#include "nav/rcm.h"
#include "robot/hal.h"

namespace fbn::robot {

struct NavigatorOptions {
  /// The sideways move between image one and image two (the paper's baseline), metres.
  double baseline_m = 0.05;
  /// The goal counts as reached within this distance of the odometry's position, metres.
  double goal_radius_m = 0.25;
  /// Cycles before giving up (a turn toward the goal counts as one).
  int max_cycles = 20;
  /// Obstacles are enlarged by the robot's radius plus this, metres: the clearance the next
  /// cycle's sideways baseline move needs wherever a drive ends.
  double clearance_margin_m = 0.06;
  /// Most translation driven per cycle before looking again, metres ...
  double max_drive_per_cycle_m = 1.0;
  /// ... unless no more than this would remain of the plan: then it is driven to its end.
  double finish_drive_m = 0.6;
  /// Goals farther than this are approached through an intermediate goal this far along their
  /// direction: depth from a 5 cm baseline is poor beyond it, metres.
  double look_ahead_m = 2.5;
  /// Planning-grid cells seeing the floor farther than this insulate, metres (≥ look_ahead_m).
  double plan_range_m = 3.0;
  /// A goal whose bearing exceeds this is turned toward before the cycle images, radians.
  double max_goal_bearing_rad = 0.5;
  /// Planning grid: the RCM reduced by this factor, each cell the minimum of its block (an
  /// obstacle anywhere in the block blocks the cell).
  int plan_downsample = 2;
  /// The source is the conducting cell nearest the bottom middle of the planning grid within
  /// this fraction of its height (bottom rows) ...
  double source_band = 0.15;
  /// ... and this fraction of its width either side of the middle ...
  double source_width = 0.45;
  /// ... whose conductivity is at least this (known free floor, not unknown).
  double source_min_conductivity = 0.9;
  /// Consecutive cycles in which the visible goal cannot be reached before reporting no path.
  int no_path_cycles = 2;
  /// Turn made when nothing conducts around the source, radians.
  double search_turn_rad = 0.6;
  /// The first leg of a plan, from the robot to the source's floor point, crosses floor below
  /// the image; it is taken only where it keeps the robot's radius plus this from every obstacle
  /// contact remembered from earlier and this cycle's views, metres.
  double leg_clearance_m = 0.02;
  /// When the cycle's goal is a stand-in (the reachable cell nearest to where the robot wants
  /// to go, on an obstacle's enlarged edge), the drive stops this short of it, metres.
  double stand_in_backoff_m = 0.2;
  /// The goal counts as hidden behind something when the depth measured around its pixel is
  /// below this fraction of its own depth; a hidden goal is approached like a far one.
  double occlusion_depth_fraction = 0.8;
  /// Backing off after a bump, metres.
  double retreat_m = 0.15;
  /// Longest a single motion may take, seconds.
  double motion_timeout_s = 60.0;
  /// "df", "potential", "harmonic" or "astar".
  std::string planner = "df";

  nav::LkHsFlowOptions flow;
  nav::FloorMotionOptions floor_motion;
  nav::DepthOptions depth;
  nav::ObstacleMapOptions obstacles;
  /// Nine moves over the half disc: five cut box corners to about 0.77 of the radius, which
  /// let drives end within a few centimetres of a corner.
  nav::EnlargementOptions enlargement{.half_disc_moves = 9};
  nav::RcmOptions rcm;

  /// Every invalid field with its value, one per line, the stages' options included (prefixed
  /// with their field name); empty when usable.
  std::string Problems() const;
  /// Throws std::invalid_argument with Problems() unless it is empty.
  void Validate() const;
};

/// What the navigator knows about its hardware that is not in the HAL: where the camera sits.
struct NavigatorSetup {
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();  ///< camera C in robot frame B
  double robot_radius_m = 0.17;
};

/// What a cycle did.
enum class CycleKind {
  kPlanned,       ///< imaged, planned and drove (part of) the path
  kTurnToGoal,    ///< the goal was outside the view: turned toward it
  kSearchTurn,    ///< nothing conducts at the source: turned to look elsewhere
  kNoPath,        ///< the visible goal is not reachable in this view
  kMotionFailed,  ///< the baseline move or a path motion ended in a timeout or a fault
};
const char* ToString(CycleKind kind);

/// Everything one cycle saw and decided, for pictures and metrics.
struct CycleRecord {
  int index = 0;
  CycleKind kind = CycleKind::kPlanned;
  nav::Pose2 odometry_start_W;  ///< where the cycle began
  CameraFrame frame1, frame2;   ///< empty for turns
  Eigen::Isometry3d X_C2C1_odometry = Eigen::Isometry3d::Identity();
  nav::FloorMotion motion;  ///< the refined motion the depth used
  cv::Mat prior_flow, flow;
  nav::DepthMap depth;
  cv::Mat basic_obstacles, enlarged_obstacles;  ///< CV_32FC1, 1 obstacle, NaN unknown
  cv::Mat conductivity;                         ///< the RCM, CV_64FC1, image size
  cv::Mat plan_grid;                            ///< the planner's grid (RCM reduced)
  nav::GridCell source, goal;                   ///< in plan_grid cells
  bool goal_is_final = false;                   ///< the cycle's goal is the real goal
  std::optional<nav::PlanResult> plan;
  std::vector<Eigen::Vector2d> waypoints_W;  ///< the turning points on the floor, odometry W
  std::vector<nav::MotionCommand> commands;  ///< the plan's commands
  int commands_driven = 0;  ///< of which this many were driven (the last maybe in part)
  std::optional<BumpReport> bump;
  std::map<std::string, double> stage_ms;  ///< wall time per stage of this cycle
};

enum class NavigationOutcome {
  kGoalReached,
  kNoPath,       ///< the goal was seen and could not be reached (no_path_cycles in a row)
  kCycleBudget,  ///< max_cycles spent
  kFault,        ///< the HAL failed (status says more)
};
const char* ToString(NavigationOutcome outcome);

struct NavigationResult {
  NavigationOutcome outcome = NavigationOutcome::kCycleBudget;
  int cycles = 0;
  int bumps = 0;
  HalStatus status;  ///< for kFault
};

class Navigator {
 public:
  /// Throws std::invalid_argument for invalid options or an unknown planner.
  Navigator(Camera& camera, Robot& robot, const NavigatorSetup& setup,
            const NavigatorOptions& options = {});
  ~Navigator();
  Navigator(const Navigator&) = delete;
  Navigator& operator=(const Navigator&) = delete;

  /// Runs cycles until the goal (a floor point in the odometry frame W) is reached or an outcome
  /// ends the run. on_cycle sees each cycle's record when the cycle ends.
  NavigationResult Run(const Eigen::Vector2d& goal_W,
                       const std::function<void(const CycleRecord&)>& on_cycle = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The stages of a cycle between the images and the planner, on the record's frame1/frame2
/// images and X_C2C1_odometry: flow (floor prior) → motion refined on the floor → depth
/// (eq. 2.4) → basic obstacle map → enlargement (`enlarger`, made for this camera and floor) →
/// RCM → planning grid. Fills the record's maps, motion and stage_ms.
void PerceivePair(const nav::PinholeCamera& camera, const nav::FloorPlane& floor_C,
                  const NavigatorOptions& options, nav::LkHsFlow& flow,
                  nav::ObstacleEnlarger& enlarger, CycleRecord& record);

/// The source cell: the conducting cell nearest the bottom middle of the planning grid within
/// `band` of its height (bottom rows) and `width` of its width either side of the middle;
/// nullopt when none conducts.
/// `acceptable`, if set, must also hold for it.
std::optional<nav::GridCell> SourceCell(const cv::Mat& plan_grid, double band, double width,
                                        const std::function<bool(nav::GridCell)>& acceptable = {});

/// The planner of a name ("df", "potential", "harmonic", "astar"); nullptr for another name.
std::unique_ptr<nav::Planner> MakePlannerByName(const std::string& name);

/// Rotate/translate commands from `pose_W` through each waypoint in turn (rotations wrapped to
/// (−π, π], zero-length legs skipped).
std::vector<nav::MotionCommand> WaypointCommands(const nav::Pose2& pose_W,
                                                 const std::vector<Eigen::Vector2d>& waypoints_W);

}  // namespace fbn::robot
