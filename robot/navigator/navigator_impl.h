#pragma once
/// @file
/// The navigator's state and its cycle's parts (private to robot/navigator/): one file per part,
/// navigator.cc runs them. Frames: W is the odometry frame the run starts in, B the robot, C the
/// camera, B1 the robot where image one was taken.

#include <chrono>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <unordered_set>
#include <utility>
#include <vector>

#include "robot/navigator/navigator.h"

namespace fbn::robot {

using Clock = std::chrono::steady_clock;

inline double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

/// Whether an obstacle-map value counts as an obstacle (unknown does not).
inline bool IsObstacle(float v) { return std::isfinite(v) && v >= nav::kDefaultObstacleThreshold; }

/// p_W in the robot frame of `pose` (W).
Eigen::Vector2d WorldToBase(const nav::Pose2& pose, const Eigen::Vector2d& p_W);

/// The last stages of PerceivePair on the record's basic obstacle map: enlargement by `enlarger`,
/// the RCM and the planning grid; adds their times to the record's stage_ms. The plan's second
/// try (tight_clearance_margin_m) calls it again with its tighter enlarger.
void EnlargeAndGrid(const nav::PinholeCamera& model, const nav::FloorPlane& floor_C,
                    const NavigatorOptions& options, nav::ObstacleEnlarger& enlarger,
                    CycleRecord& record);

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
  int usable_search_views = 0;  ///< of the current search's views, those usable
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
  // (left when the record has no grid), counting the record's view if usable (ViewUsable). False
  // when the HAL failed (record_status says why).
  bool SearchTurn(CycleRecord& record);

  Impl(Camera& c, Robot& r, const NavigatorSetup& s, const NavigatorOptions& o);

  // Where the robot is, odometry W: the odometry corrected by the views (PoseEstimate).
  nav::Pose2 Pose() const { return estimate.Corrected(robot.odometry_pose()); }

  // Starts a motion and waits for it; counts bumps; backs off after one.
  MotionResult Drive(const nav::MotionCommand& command, CycleRecord& record);

  // The floor point (B frame) of a plan-grid cell's centre pixel; nullopt off the floor.
  std::optional<Eigen::Vector2d> CellToFloor_B(nav::GridCell cell) const;

  // The floor point (B frame) of every planning-grid cell (row-major, plan_cols wide): the
  // mount is rigid, so they are the same in every cycle.
  void TabulateCellFloor();

  // The floor point (W) of pixel (k, l) of a view from X_WC (eq. 2.3); nullopt where the pixel
  // does not see the floor or sees it beyond range_m.
  std::optional<Eigen::Vector2d> FloorPoint_W(const Eigen::Isometry3d& X_WC, int k, int l,
                                              double range_m) const;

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
  void Remember(const CycleRecord& record, const nav::Pose2& pose1, bool refined);

  // The centres of the enclosure memory's cells that hold at least face_min_points points of
  // obstacle faces in this view (NavigatorOptions::face_min_height_m): the points X_W = X_WC·Z·p
  // (eq. 2.3) of the planned-on obstacle map's obstacle pixels with a valid depth, in every
  // face_stride_px-th row and column, face_min_height_m to face_max_height_m above the floor and
  // within face_range_m of the camera on the floor.
  std::vector<Eigen::Vector2d> FaceCells(const CycleRecord& record,
                                         const Eigen::Isometry3d& X_WC) const;

  // The enclosure test's clearance: a robot a cell narrower than this one (the memory's cells lie
  // up to half a cell off the obstacles' faces on either side of a gap).
  double EnclosureClearance_m() const;

  // The enclosure test's verdict on `map` (the enclosure memory, or a copy of it) on the way
  // from here_W to the goal; kNoJudgement without a floor memory or before the first view.
  MemoryVerdict EnclosureVerdict(const FloorMemory& map, const Eigen::Vector2d& here_W,
                                 const Eigen::Vector2d& goal_W) const;

  // Counts an enclosed verdict toward memory_no_path_cycles once per new view of the enclosure
  // memory (a turn adds no evidence); any other verdict ends the streak. True once it is reached.
  bool EnclosedLongEnough(MemoryVerdict verdict);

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
                              CycleRecord& record);

  // The side and length of the next baseline move: the preferred side (alternating) if its
  // sideways leg keeps clear of the remembered contacts, else the other; where neither side has
  // room for baseline_m (a passage barely wider than the robot), the longest leg, in steps of
  // baseline_step_m down to min_baseline_m, that one side has room for (the depth is computed
  // from the motion measured, whatever its length). With no room at all the robot first backs
  // off retreat_m along its heading (the way it came) and moves baseline_m.
  double ChooseBaseline(CycleRecord& record);

  // A closed bump switch is an obstacle touching the robot's edge somewhere in that switch's
  // sector (the switches are kBumpSwitchSpacing_rad apart): contacts.bump_arc_points contacts
  // spread evenly over the sector's middle bump_arc_fraction, just outside the edge.
  void RememberBump(const BumpReport& bump);

  void AddContact(const Eigen::Vector2d& p_W);

  // Blocks the planning-grid cells whose floor point lies within the robot's radius plus
  // leg_clearance_m of where a bump switch closed: an obstacle the views missed (a low one,
  // seen too small to grow) must not be driven into again.
  void BlockBumps(cv::Mat& grid, const nav::Pose2& pose1) const;

  // Drops the remembered contacts the robot's disc has just swept from a to b without a bump:
  // nothing stands there (a contact within contacts.swept_margin_m of the disc's edge is kept).
  void Forget(const Eigen::Vector2d& a, const Eigen::Vector2d& b);

  // Whether the robot's disc can drive the straight leg a → b (W) without coming within its
  // radius plus clearance_m of one of `contacts` it is not that close to already.
  bool LegClearOf(const std::vector<Eigen::Vector2d>& contacts, const Eigen::Vector2d& a,
                  const Eigen::Vector2d& b, double clearance_m) const;

  // LegClearOf the remembered contacts with leg_clearance_m.
  bool LegClear(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;

  // Sets last_view_W to this view's obstacle contacts: in every second column, the lowest pixel
  // of the lowest run of contacts.low_run_px obstacle pixels whose base is in view (a run that
  // starts at the searched rows' bottom edge is the image border cutting an obstacle, or the
  // map's border band: the search goes on above it), mapped to the floor (eq. 2.3) within
  // plan_range_m. The next cycle's first leg crosses floor below its image, which this view
  // saw: a low obstacle there (a marker) shows as a blob too short for the contact memory.
  void LastViewContacts(const CycleRecord& record, const nav::Pose2& pose1);

  // Whether something stands in front of the goal in view one: the depth measured around the
  // goal's cell is well short of the goal's own depth (unknown depth is no evidence).
  bool Occluded(const CycleRecord& record, const Eigen::Vector2d& goal_B, nav::GridCell cell) const;

  // The plan-grid cell seeing the floor point p_B, clamped into the grid; also whether it was
  // inside the image (in front of the camera, within the frame).
  std::pair<nav::GridCell, bool> FloorToCell(const Eigen::Vector2d& p_B,
                                             const cv::Size& grid) const;

  // A frame fit to be a view (JudgeFrame): captured after the last motion ended, when the
  // camera's and the robot's clocks compare, and for the second view after the first. Stale
  // frames are grabbed past, up to fresh_frame_grabs in all; then a kTimeout naming the times.
  GrabResult GrabView(std::optional<double> first_view_s);

  // ---- The run (navigator.cc) ----
  /// What a part of the cycle leaves to do: go on with this cycle, begin the next one, or end
  /// the run with `outcome`. A part that ends its cycle has emitted the cycle's record.
  struct Step {
    enum class Kind { kGoOn, kNextCycle, kEndRun } kind = Kind::kGoOn;
    NavigationOutcome outcome = NavigationOutcome::kCycleBudget;
  };
  static Step GoOn() { return {}; }
  static Step NextCycle() { return {Step::Kind::kNextCycle}; }
  static Step EndRun(NavigationOutcome outcome) { return {Step::Kind::kEndRun, outcome}; }
  static bool Ends(const Step& step) { return step.kind != Step::Kind::kGoOn; }

  const std::function<void(const CycleRecord&)>* on_cycle = nullptr;  ///< Run's
  NavigationResult run_result;  ///< the run's; Finish completes it
  int no_path_streak = 0;       ///< views in a row whose visible goal could not be reached
  double best_goal_distance_m = std::numeric_limits<double>::infinity();  ///< nearest yet
  int last_progress_cycle = 0;  ///< the cycle that came memory_progress_m nearer than before

  /// The loop: a cycle until the pose is within goal_radius_m of the goal, a part ends the run,
  /// a stop or max_cycles.
  NavigationResult Run(const Eigen::Vector2d& goal_W,
                       const std::function<void(const CycleRecord&)>& on_cycle);
  /// One cycle of a robot not yet at the goal, part by part: choose an aim, go on searching or
  /// turn to the aim, perceive a pair, update the memories, plan, check the legs, drive.
  Step Cycle(const Eigen::Vector2d& goal_W, CycleRecord& record);
  /// The run's result: `outcome` after `cycles`; a fault or a stop leaves the robot halted
  /// (whatever the HAL said) and times the halt; a stop turns any outcome but the goal into
  /// kStopped.
  NavigationResult Finish(NavigationOutcome outcome, int cycles);
  /// Whether `pose` (W) is within goal_radius_m of goal_W.
  bool Arrived(const nav::Pose2& pose, const Eigen::Vector2d& goal_W) const;
  /// Whether the record's image one is usable (NavigatorOptions::min_view_contrast_ratio): only
  /// a usable view adds to the memories or counts toward no path.
  bool ViewUsable(const CycleRecord& record) const;
  /// Hands the record to Run's on_cycle.
  void Emit(const CycleRecord& record) const;
  /// Ends the cycle as kNoPath, emitted; the run ends with kNoPath.
  Step NoPath(CycleRecord& record);

  // ---- Choose an aim (aim.cc) ----
  /// Tracks the run's progress (the run is stalled after memory_stall_cycles cycles that came no
  /// memory_progress_m nearer the goal than it has ever been) and aims (AimFromMemory, steering
  /// only when stalled).
  MemoryVerdict ChooseAim(const Eigen::Vector2d& goal_W, CycleRecord& record);

  // ---- Perceive a pair (perceive_pair.cc) ----
  /// Image one, the baseline move (DriveBaseline), image two (GrabView), then PerceivePair and
  /// the fusion of the measured motion into the pose. pose1_W: where image one was taken.
  Step PerceiveCycle(CycleRecord& record, nav::Pose2& pose1_W);

  // ---- Plan (plan_view.cc) ----
  /// A view's plan: the source, the plan to the final goal or the stand-in, and the one to drive.
  struct ViewPlan {
    std::optional<nav::GridCell> source;
    nav::PlanResult first;      ///< to the final goal, or to the stand-in
    nav::PlanResult plan;       ///< the one to drive
    bool final_failed = false;  ///< the visible final goal could not be reached
    nav::GridCell target;       ///< the final goal's cell, or the look-ahead point's
  };
  /// Plans on the record's grid in view one's robot frame (pose1_W) toward the record's aim: the
  /// source (SourceCell on known free floor whose first leg keeps leg_clearance_m from the
  /// remembered and the last view's contacts), the final goal when it is in view, within
  /// look_ahead_m and not occluded, else the stand-in (the reachable cell nearest the aim); when
  /// nothing is drivable and the tight margin is smaller, again on a grid enlarged by it. Sets
  /// the record's source, goal, goal_is_final and tight_clearance; adds to stage_ms["plan"] from
  /// `t` (restarted for the second try); takes this view's contacts (LastViewContacts).
  ViewPlan PlanOnView(CycleRecord& record, const nav::Pose2& pose1_W, Clock::time_point& t);
  /// Whether the plan can be driven: a source, a plan, and a goal other than the source.
  bool Drivable(const ViewPlan& plan, const CycleRecord& record) const;

  // ---- Check the legs (legs.cc) ----
  /// The plan's turning points on the floor (eq. 2.3) in W as the record's waypoints, the
  /// commands from the pose through them, and this cycle's drive (returned, m): all of it when
  /// within max_drive_per_cycle_m + finish_drive_m, else max_drive_per_cycle_m; a stand-in goal
  /// (on an obstacle's enlarged edge) is stopped stand_in_backoff_m short of.
  double LegsToDrive(const nav::PlanResult& plan, bool stand_in, const nav::Pose2& pose1_W,
                     CycleRecord& record);

  // ---- Drive (drive.cc) ----
  /// A motion that did not finish: the cycle is kMotionFailed, emitted; a fault ends the run.
  Step Failed(CycleRecord& record, const MotionResult& motion);
  /// A HAL fault outside a motion (a grab): emitted; the run ends kFault.
  Step Faulted(CycleRecord& record, const HalStatus& status);
  /// Turns toward the aim when it lies more than max_goal_bearing_rad off the heading (not
  /// while searching: the robot looks where it turned until it plans again); the cycle ends.
  Step TurnToAim(CycleRecord& record);
  /// The sideways baseline move (rotate ±90°, translate baseline_m, rotate back), alternating
  /// sides; after a bump the robot faces the way it came and backs off retreat_m.
  Step DriveBaseline(double baseline_m, CycleRecord& record);
  /// The record's commands, translations cut to budget_m in all; the cycle ends.
  Step DrivePlan(double budget_m, CycleRecord& record);

  // ---- Recover (recover.cc) ----
  /// Carries a search over from the last cycle; one that has turned a full circle without a way
  /// out ends the run kNoPath (nothing conducts), or kViewsUnusable when none of its views was
  /// usable (NavigatorOptions::min_view_contrast_ratio: nothing was seen).
  Step ContinueSearch(CycleRecord& record);
  /// A search turn (SearchTurn) ends the cycle; a HAL fault in it ends the run.
  Step SearchOrFault(CycleRecord& record);
  /// What the view's plan allows: a search turn without a source or a drivable plan; kNoPath
  /// once the visible goal has been unreachable for no_path_cycles views and the floor memory
  /// (`memory`) shows no way either; else the record's plan, to drive.
  Step JudgePlan(const ViewPlan& plan, MemoryVerdict memory, CycleRecord& record,
                 Clock::time_point t);
};

}  // namespace fbn::robot
