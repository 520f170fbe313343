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
///
/// A floor memory (robot/navigator/floor_memory.h) accumulates the views' free floor and obstacle
/// contacts in W. It steers only when the run stalls (the way round lies outside the view): the
/// cycle then aims at a point of the memory's plan instead of the goal, and the per-view plan
/// drives there. When the enclosure memory (the floor memory's evidence and the obstacles' faces)
/// shows no way to the goal, even through unknown floor, the run reports no path. docs/run.md
/// describes the whole policy (sources, search turns, obstacle and floor memory).

#include <atomic>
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
#include "nav/floor_layer_check.h"
#include "nav/floor_motion.h"
#include "nav/floor_plane.h"
#include "nav/lk_hs_flow.h"
#include "nav/obstacle_enlargement.h"
#include "nav/obstacle_map.h"
#include "nav/path_search.h"
#include "nav/planner.h"
#include "nav/rcm.h"
#include "nav/view_quality.h"
#include "robot/hal/hal.h"
#include "robot/navigator/floor_memory.h"
#include "robot/navigator/pose_estimate.h"

namespace fbn::robot {

/// How the navigator turns a view's obstacle pixels and its bumps into remembered floor contacts
/// (odometry W). The pixel counts are not scaled to the camera's width (ScaledToImageWidth).
struct ContactOptions {
  /// Contacts are remembered once per cell of this side (a de-duplication grid), metres.
  double cell_m = 0.02;
  /// An obstacle's contact is the lowest pixel of a vertical run of this many obstacle pixels.
  int min_run_px = 8;
  /// A low obstacle's contact in the last view: the lowest pixel of a run of this many obstacle
  /// pixels (a 2 cm marker 0.5 m away is a blob shorter than min_run_px).
  int low_run_px = 4;
  /// Rows at the image's bottom edge not searched (the derivatives' border).
  int border_rows_px = 3;
  /// An obstacle base point enters the floor memory when the next searched column on either side
  /// has one within this distance, metres.
  double neighbour_m = 0.08;
  /// A bump's contacts are remembered this far outside the robot's edge, metres ...
  double bump_offset_m = 0.01;
  /// ... this many of them, spread evenly over this fraction of the closed switch's sector
  /// (nav::kBumpSwitchSpacing_rad wide, centred on the switch): the switch says only that
  /// something touches the edge somewhere in its sector. 1: one contact, at the switch's centre.
  int bump_arc_points = 5;
  double bump_arc_fraction = 1.0;
  /// A swept disc clears remembered contacts this far inside its edge, metres.
  double swept_margin_m = 0.02;

  /// Calls visit(key, field) for every field of `self` in declaration order (VisitFields of the
  /// stages' options).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("cell_m", self.cell_m);
    visit("min_run_px", self.min_run_px);
    visit("low_run_px", self.low_run_px);
    visit("border_rows_px", self.border_rows_px);
    visit("neighbour_m", self.neighbour_m);
    visit("bump_offset_m", self.bump_offset_m);
    visit("bump_arc_points", self.bump_arc_points);
    visit("bump_arc_fraction", self.bump_arc_fraction);
    visit("swept_margin_m", self.swept_margin_m);
  }

  /// Every invalid field with its value, one per line; empty when usable.
  std::string Problems() const;
};

struct NavigatorOptions {
  /// The sideways move between image one and image two (the paper's baseline), metres.
  double baseline_m = 0.05;
  /// Where neither side has room for baseline_m, the move is shortened down to this, metres ...
  double min_baseline_m = 0.02;
  /// ... in steps of this, metres.
  double baseline_step_m = 0.01;
  /// The goal counts as reached within this distance of the odometry's position, metres.
  double goal_radius_m = 0.25;
  /// Cycles before giving up (a turn toward the goal counts as one).
  int max_cycles = 20;
  /// Obstacles are enlarged by the robot's radius plus this, metres: the clearance the next
  /// cycle's sideways baseline move needs wherever a drive ends, and room for the enlargement's
  /// rounding of box corners and for the contacts' error from estimated depth. (2 cm opens the
  /// 0.44 m corridor and the 0.45 m gap of scenes/, but the paper's scene then brushes a box
  /// corner on its way through the first pair.) The margins here are tuned on the checked map;
  /// ForBasicObstacleMap() gives the basic map's.
  double clearance_margin_m = 0.08;
  /// When a view gives no source, or no plan, with clearance_margin_m, it is enlarged again by
  /// the radius plus this (≤ clearance_margin_m) and planned once more, its first leg checked
  /// with leg_clearance_m less the margins' difference (not below 0): a tight gap the robot
  /// stands in or faces is passed with the smaller margins rather than searched around. Equal
  /// to clearance_margin_m: no second try.
  double tight_clearance_margin_m = 0.03;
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
  /// Consecutive cycles in which the visible goal cannot be reached before reporting no path
  /// (unless the floor memory shows a way to it).
  int no_path_cycles = 2;
  /// Turn made when nothing conducts around the source, radians.
  double search_turn_rad = 0.6;
  /// The first leg of a plan, from the robot to the source's floor point, crosses floor below
  /// the image; it is taken only where it keeps the robot's radius plus this from every obstacle
  /// contact remembered from earlier and this cycle's views, and from every contact of the last
  /// imaging cycle's view, low obstacles included, metres.
  double leg_clearance_m = 0.03;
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
  /// Frames grabbed in a row for a view before a stale run of them (JudgeFrame) fails the cycle
  /// (NavigationOutcome::kFault, the robot halted).
  int fresh_frame_grabs = 10;
  /// A view is usable when its fine texture stands at least this far above its noise
  /// (nav::ViewQuality::contrast_ratio of image one, measured with `view_quality`). A search that
  /// turns a full circle without one usable view ends kViewsUnusable, not kNoPath.
  double min_view_contrast_ratio = 7.0;
  /// "df", "potential", "harmonic" or "astar".
  std::string planner = "df";
  /// Plan on the floor memory too (below); false: the paper's per-view cycle alone.
  bool use_floor_memory = true;
  /// The floor memory's unknown cells conduct this (known free floor conducts 1), so the
  /// memory's plans prefer floor that was seen free.
  double memory_unknown_conductivity = 0.6;
  /// The memory's planning window holds the robot, the goal and every observed cell, and this
  /// much unknown floor around them, metres.
  double memory_margin_m = 1.0;
  /// The planner on the floor memory's grid, which only chooses where to aim: the shortest way
  /// ("astar") keeps the side of an obstacle it chose from one cycle to the next, where a field
  /// line from a source standing at an obstacle's corner may leave either way.
  std::string memory_planner = "astar";
  /// The per-view cycle alone aims at the goal; the floor memory's plan chooses the aim once
  /// the run stalls: after this many cycles (turns included) that came no memory_progress_m
  /// nearer the goal than it has ever been (the way round lies outside the view) ...
  int memory_stall_cycles = 4;
  /// ... metres; then it aims at the farthest point of the memory's plan in a straight line
  /// of sight, or at the plan's point this far along it when that is nearer, metres.
  double memory_progress_m = 0.25;
  double memory_min_aim_m = 0.8;
  /// The floor memory takes floor seen within this distance, metres (≤ plan_range_m): farther,
  /// the obstacle map's specks outnumber its obstacles.
  double memory_range_m = 2.5;
  /// Imaging cycles in a row in which the enclosure memory shows the goal enclosed (no way to
  /// it even through unknown floor) before reporting no path.
  int memory_no_path_cycles = 2;
  /// The enclosure memory, which alone judges that the goal is enclosed, takes the floor
  /// memory's evidence and also the obstacles' faces: the points (eq. 2.3 with the estimated
  /// depth Z, X = Z·p) of obstacle pixels, in every face_stride_px-th row and column, that stand
  /// face_min_height_m to face_max_height_m above the floor within face_range_m of the camera. A
  /// cell with face_min_points of them in one view counts as two views' obstacle: a face seen
  /// whole and near is where it stands, while a contact seen from near the face lies behind it
  /// (docs/run.md, "The enclosure memory"). Floor points (height near 0, also where the obstacle
  /// map errs) and the boxes' tops and their smear onto what lies behind (above
  /// face_max_height_m) are left out.
  double face_min_height_m = 0.05;
  double face_max_height_m = 0.40;
  double face_range_m = 1.5;
  int face_stride_px = 2;
  int face_min_points = 10;

  FloorMemoryOptions floor_memory;
  ContactOptions contacts;
  /// How the views' measured motion corrects the odometry (robot/navigator/pose_estimate.h):
  /// every pose the navigator uses — the memories, the plans, "arrived" — is the corrected one.
  PoseCorrectionOptions pose_correction;
  nav::ViewQualityOptions view_quality;  ///< how min_view_contrast_ratio's ratio is measured

  /// The flow the closed loop was tuned with (LkHsFlowOptions::ForNavigation), not the flow's
  /// own defaults.
  nav::LkHsFlowOptions flow = nav::LkHsFlowOptions::ForNavigation();
  nav::FloorMotionOptions floor_motion;
  nav::DepthOptions depth;
  nav::ObstacleMapOptions obstacles;
  /// Whether the maps are enlarged and planned on (and scored) after stage 4's check against the
  /// images (nav::ObstacleMapFromPair, nav/floor_layer_check.h), which gives the ramps of false
  /// obstacles beside every obstacle back to the floor, rather than the basic map. The floor
  /// memory and the leg checks take the basic map's contacts either way. The margins above are
  /// the checked map's: without its ramps every obstacle's near side lies 5–10 cm nearer than on
  /// the basic map (docs/suite.md, "The checked map in the loop").
  bool plan_on_checked_obstacles = true;
  /// The check's options, used when plan_on_checked_obstacles is set.
  nav::FloorLayerCheckOptions floor_layer;
  /// Nine moves over the half disc: five cut box corners to about 0.77 of the radius, which
  /// let drives end within a few centimetres of a corner.
  nav::EnlargementOptions enlargement{.half_disc_moves = 9};
  nav::RcmOptions rcm;
  /// The settings in pixels above are tuned at kTunedImageWidth_px; with this set the navigator
  /// scales them to its camera's width (ScaledToImageWidth), so a VGA camera sees the same
  /// angles and floor areas.
  bool scale_to_image_width = true;

  /// Calls visit(key, field) for every field of `self` (const or not) in declaration order, the
  /// stages' options as nested objects with their own VisitFields: the settings file's keys
  /// (robot/navigator/navigator_settings.h).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("baseline_m", self.baseline_m);
    visit("min_baseline_m", self.min_baseline_m);
    visit("baseline_step_m", self.baseline_step_m);
    visit("goal_radius_m", self.goal_radius_m);
    visit("max_cycles", self.max_cycles);
    visit("clearance_margin_m", self.clearance_margin_m);
    visit("tight_clearance_margin_m", self.tight_clearance_margin_m);
    visit("max_drive_per_cycle_m", self.max_drive_per_cycle_m);
    visit("finish_drive_m", self.finish_drive_m);
    visit("look_ahead_m", self.look_ahead_m);
    visit("plan_range_m", self.plan_range_m);
    visit("max_goal_bearing_rad", self.max_goal_bearing_rad);
    visit("plan_downsample", self.plan_downsample);
    visit("source_band", self.source_band);
    visit("source_width", self.source_width);
    visit("source_min_conductivity", self.source_min_conductivity);
    visit("no_path_cycles", self.no_path_cycles);
    visit("search_turn_rad", self.search_turn_rad);
    visit("leg_clearance_m", self.leg_clearance_m);
    visit("stand_in_backoff_m", self.stand_in_backoff_m);
    visit("occlusion_depth_fraction", self.occlusion_depth_fraction);
    visit("retreat_m", self.retreat_m);
    visit("motion_timeout_s", self.motion_timeout_s);
    visit("fresh_frame_grabs", self.fresh_frame_grabs);
    visit("min_view_contrast_ratio", self.min_view_contrast_ratio);
    visit("planner", self.planner);
    visit("use_floor_memory", self.use_floor_memory);
    visit("memory_unknown_conductivity", self.memory_unknown_conductivity);
    visit("memory_margin_m", self.memory_margin_m);
    visit("memory_planner", self.memory_planner);
    visit("memory_stall_cycles", self.memory_stall_cycles);
    visit("memory_progress_m", self.memory_progress_m);
    visit("memory_min_aim_m", self.memory_min_aim_m);
    visit("memory_range_m", self.memory_range_m);
    visit("memory_no_path_cycles", self.memory_no_path_cycles);
    visit("face_min_height_m", self.face_min_height_m);
    visit("face_max_height_m", self.face_max_height_m);
    visit("face_range_m", self.face_range_m);
    visit("face_stride_px", self.face_stride_px);
    visit("face_min_points", self.face_min_points);
    visit("floor_memory", self.floor_memory);
    visit("contacts", self.contacts);
    visit("pose_correction", self.pose_correction);
    visit("view_quality", self.view_quality);
    visit("flow", self.flow);
    visit("floor_motion", self.floor_motion);
    visit("depth", self.depth);
    visit("obstacles", self.obstacles);
    visit("plan_on_checked_obstacles", self.plan_on_checked_obstacles);
    visit("floor_layer", self.floor_layer);
    visit("enlargement", self.enlargement);
    visit("rcm", self.rcm);
    visit("scale_to_image_width", self.scale_to_image_width);
  }

  /// The defaults with plan_on_checked_obstacles off and the margins the basic map was tuned
  /// with (clearance_margin_m 0.06, tight_clearance_margin_m and leg_clearance_m 0.02): its
  /// ramps beside obstacles add 5–10 cm to their near sides.
  static NavigatorOptions ForBasicObstacleMap();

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
  kPlanned,        ///< imaged, planned and drove (part of) the path
  kTurnToGoal,     ///< the goal was outside the view: turned toward it
  kSearchTurn,     ///< nothing conducts at the source: turned to look elsewhere
  kNoPath,         ///< the visible goal is not reachable in this view, or the floor memory shows it
                   ///< enclosed
  kMotionFailed,   ///< the baseline move or a path motion ended in a timeout or a fault
  kViewsUnusable,  ///< a search turned a full circle and no view in it was usable
};
const char* ToString(CycleKind kind);

/// Everything one cycle saw and decided, for pictures and metrics.
struct CycleRecord {
  int index = 0;
  CycleKind kind = CycleKind::kPlanned;
  nav::Pose2 odometry_start_W;  ///< where the cycle began, by the odometry
  nav::Pose2 pose_start_W;      ///< where the cycle began, by the corrected pose (PoseEstimate)
  /// What the pose estimate did with the refined motion of the views (unset: none measured).
  std::optional<FusionResult> pose_fusion;
  /// Image one's noise and texture (unset for turns): usable when contrast_ratio reaches
  /// NavigatorOptions::min_view_contrast_ratio.
  std::optional<nav::ViewQuality> view_quality;
  CameraFrame frame1, frame2;  ///< empty for turns
  Eigen::Isometry3d X_C2C1_odometry = Eigen::Isometry3d::Identity();
  nav::FloorMotion motion;  ///< the refined motion the depth used
  cv::Mat prior_flow, flow;
  nav::DepthMap depth;
  /// The obstacle maps, CV_32FC1, 1 obstacle, NaN unknown: the map that is enlarged, planned on
  /// and scored (the basic map, or with plan_on_checked_obstacles the map checked against the
  /// images, nav::ObstacleMapFromPair); the basic map, whose contacts and free floor the floor
  /// memory and the leg checks take (its ramps beside obstacles bring their contacts nearer, the
  /// margin those checks were tuned with); the enlarged map.
  cv::Mat obstacles, basic_obstacles, enlarged_obstacles;
  cv::Mat conductivity;        ///< the RCM, CV_64FC1, image size
  cv::Mat plan_grid;           ///< the planner's grid (RCM reduced)
  nav::GridCell source, goal;  ///< in plan_grid cells
  bool goal_is_final = false;  ///< the cycle's goal is the real goal
  std::optional<nav::PlanResult> plan;
  std::vector<Eigen::Vector2d> waypoints_W;  ///< the turning points on the floor, odometry W
  /// Where the cycle aimed, odometry W: the goal, or the point the floor memory's plan steers
  /// toward when its way to the goal bends out of the straight line.
  Eigen::Vector2d aim_W = Eigen::Vector2d::Zero();
  bool aim_is_goal = true;
  /// The floor memory's plan from the robot toward the goal, odometry W (empty when none).
  std::vector<Eigen::Vector2d> memory_path_W;
  std::vector<nav::MotionCommand> commands;  ///< the plan's commands
  int commands_driven = 0;  ///< of which this many were driven (the last maybe in part)
  /// The maps and the plan are those of tight_clearance_margin_m (the second try).
  bool tight_clearance = false;
  std::optional<BumpReport> bump;
  std::map<std::string, double> stage_ms;  ///< wall time per stage of this cycle
};

enum class NavigationOutcome {
  kGoalReached,
  kNoPath,  ///< the goal was seen and could not be reached (no_path_cycles in a row), or the floor
            ///< memory shows it enclosed
  kCycleBudget,  ///< max_cycles spent
  kFault,        ///< the HAL failed, or no fresh frame came (status says more); robot halted
  kStopped,      ///< Run's stop flag was raised (Ctrl-C, SIGTERM); the robot halted
  /// A search turned a full circle without a way and without one usable view (too dark, too
  /// little texture: NavigatorOptions::min_view_contrast_ratio): nothing is known of the way.
  kViewsUnusable,
};
const char* ToString(NavigationOutcome outcome);

struct NavigationResult {
  NavigationOutcome outcome = NavigationOutcome::kCycleBudget;
  int cycles = 0;
  int bumps = 0;
  HalStatus status;  ///< for kFault
  /// For kFault and kStopped: from the moment the run noticed the fault (or the stop) to the
  /// return of the Robot::Halt() it then sent, seconds; negative otherwise.
  double halt_latency_s = -1.0;
  HalStatus halt_status;  ///< what that Halt() returned
  /// Where the run ended by the corrected pose (PoseEstimate), odometry W.
  nav::Pose2 final_pose_W;
};

/// Whether a frame may be taken as a view.
enum class FrameFreshness {
  kFresh,
  kBeforeMotionEnd,    ///< captured before the last motion ended: taken while moving
  kNotAfterFirstView,  ///< the second view is not later than the first: the same frame again
};

/// A frame captured at timestamp_s is fresh when it is not before motion_end_s (when given: the
/// camera's and the robot's clocks are of one kind, HalClock) and, for the second view, strictly
/// after first_view_s (when given). NaN times are never fresh.
FrameFreshness JudgeFrame(double timestamp_s, std::optional<double> motion_end_s,
                          std::optional<double> first_view_s);

/// The image width the pixel settings of NavigatorOptions are tuned at (the WAT-902A at 320×240).
inline constexpr int kTunedImageWidth_px = 320;

/// `options` with its pixel settings scaled from kTunedImageWidth_px to width_px, s = width_px /
/// kTunedImageWidth_px: lengths in pixels ×s, rounded for counts, at least 1
/// (plan_downsample, depth.min_parallax_px, depth.texture_window_sigma_px,
/// depth.texture_presmoothing_sigma_px, obstacles.derivative_step_px,
/// obstacles.unknown_bottom_rows, floor_motion.sample_stride_px, floor_motion.cauchy_scale_px,
/// floor_motion.inlier_threshold_px; floor_layer's search and window half-sizes and
/// uniform_edge_reach_px, rounded, 0 staying 0), areas ×s²
/// (floor_layer.uniform_min_area_px), and depth.min_texture_eigenvalue and
/// floor_layer.uniform_max_eigenvalue, squared derivatives per pixel, ×1/s². At the tuned width it
/// returns `options` unchanged. The flow's options are not scaled: its pyramid adapts by itself,
/// and its figures at 640×480 (docs/flow.md) are with its defaults.
NavigatorOptions ScaledToImageWidth(const NavigatorOptions& options, int width_px);

class Navigator {
 public:
  /// Throws std::invalid_argument for invalid options or an unknown planner.
  Navigator(Camera& camera, Robot& robot, const NavigatorSetup& setup,
            const NavigatorOptions& options = {});
  ~Navigator();
  Navigator(const Navigator&) = delete;
  Navigator& operator=(const Navigator&) = delete;

  /// Runs cycles until the goal (a floor point in the odometry frame W) is reached or an outcome
  /// ends the run. on_cycle sees each cycle's record when the cycle ends. `stop`, if given, is
  /// read before every cycle and motion: once set, the run halts the robot and ends kStopped (to
  /// cut a blocking motion short, also call Robot::Interrupt()). A kFault or kStopped run halts
  /// the robot before it returns.
  NavigationResult Run(const Eigen::Vector2d& goal_W,
                       const std::function<void(const CycleRecord&)>& on_cycle = {},
                       const std::atomic<bool>* stop = nullptr);

  /// The options in effect: those given, scaled to the camera's width (scale_to_image_width).
  const NavigatorOptions& options() const;
  /// What the runs so far accumulated about the floor (odometry W).
  const FloorMemory& floor_memory() const;
  /// The floor memory's evidence and the obstacles' faces, which alone judges that the goal is
  /// enclosed (NavigatorOptions::face_min_points).
  const FloorMemory& enclosure_memory() const;
  /// What the navigator's enclosure test says of `memory` between here_W and goal_W (its
  /// clearance, margin and goal radius): for checking a verdict against ground truth.
  MemoryVerdict JudgeEnclosureOf(const FloorMemory& memory, const Eigen::Vector2d& here_W,
                                 const Eigen::Vector2d& goal_W) const;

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
