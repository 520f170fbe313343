#pragma once
/// @file
/// What a navigation run records without ground truth, the same for `fbn navigate` on any HAL
/// backend and for `fbn run` in the simulator (which adds its ground-truth scores on top):
///   - per cycle: a JSON object (CycleJson), a progress line (CycleLine) and, for an imaging
///     cycle, the paper's eight panels (cycles/NN/*.png and panels.png);
///   - per run: metrics (outcome, cycles, bumps, odometry path, stage times, the cycles' objects)
///     and report.html.
/// docs/run.md lists the files and keys.

#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "nav/pose2.h"
#include "robot/hal/hal.h"
#include "robot/navigator/navigator.h"
#include "robot/output/output_dir.h"

namespace fbn::robot {

/// A cycle's facts from its record: cycle, kind, odometry_start_W, commands, commands_driven,
/// bump (switch name or null), plan_status (when planned), goal_is_final, aim_W, aim_is_goal,
/// tight_clearance, and for an imaging cycle stage_ms and the two frames' timestamp_s.
nlohmann::json CycleJson(const CycleRecord& record);

/// "cycle  3: planned       odometry (1.67, -0.34) m", the odometry of the cycle's start.
std::string CycleLine(const CycleRecord& record);

/// The paper's eight panels of an imaging cycle, in its order, each with its caption: the two
/// images, the flow's needles, depth, obstacles, the RCM, the dynamic field, the motion path.
std::vector<std::pair<std::string, cv::Mat>> CyclePanels(const CycleRecord& record,
                                                         const nav::PinholeCamera& camera,
                                                         int plan_downsample);

/// The median of `values`; NaN when empty.
double Median(std::vector<double> values);
/// The length of a polyline, metres.
double PolylineLength_m(const std::vector<Eigen::Vector2d>& points);
/// `value` as JSON, null when not finite.
nlohmann::json NumberOrNull(double value);

/// A robot that records its odometry after every motion (and before the first), forwarding every
/// call to the robot it wraps. after_motion, if set, is told after each record.
class TrackingRobot final : public Robot {
 public:
  explicit TrackingRobot(Robot& robot, std::function<void()> after_motion = {});
  HalStatus TranslateRelative(double distance_m) override;
  HalStatus RotateRelative(double angle_rad) override;
  HalStatus SetTranslateVelocity(double velocity_mps) override;
  HalStatus SetRotateVelocity(double velocity_radps) override;
  HalStatus Halt() override;
  MotionResult WaitUntilIdle(double timeout_s) override;
  MotionResult Wait(double duration_s) override;
  HalStatus Service() override;
  nav::Pose2 odometry_pose() const override;
  std::uint8_t bump_mask() const override;
  bool moving() const override;
  RobotHealth health() const override;
  HalClock clock() const override;
  void Interrupt() noexcept override;

  /// The odometry positions recorded, W.
  const std::vector<Eigen::Vector2d>& odometry_W() const { return odometry_W_; }

 private:
  void Record();
  Robot& robot_;
  std::function<void()> after_motion_;
  std::vector<Eigen::Vector2d> odometry_W_;
};

/// Collects a run's cycles: their JSON, stage times, plans and aims, and writes their panels.
class NavigationLog {
 public:
  /// `out` may be null (nothing written); panels: write the eight panels of imaging cycles.
  NavigationLog(OutputDir* out, const nav::PinholeCamera& camera, int plan_downsample, bool panels);

  /// Takes a cycle as it ends; returns its JSON (CycleJson, with "panels" when written), which
  /// the caller may extend until the next Add.
  nlohmann::json& Add(const CycleRecord& record);

  /// The run's metrics without ground truth: outcome, cycles, bumps, fault (when one),
  /// odometry_path_length_m, final_odometry_W, wall_time_s, stage_time_ms (the median per stage
  /// over imaging cycles), cycle_metrics (every cycle's object).
  nlohmann::json Metrics(const NavigationResult& result, const TrackingRobot& robot,
                         double wall_time_s) const;

  const std::vector<Eigen::Vector2d>& planned_W() const { return planned_W_; }
  const std::vector<Eigen::Vector2d>& aims_W() const { return aims_W_; }
  /// The eight panels of the cycle Add took last as written (caption, PNG bytes); empty when it
  /// wrote none (a turn, no output folder, panels off).
  const std::vector<std::pair<std::string, std::string>>& last_panels_png() const {
    return last_panels_png_;
  }

 private:
  OutputDir* out_;
  const nav::PinholeCamera& camera_;
  int plan_downsample_;
  bool panels_;
  nlohmann::json cycles_ = nlohmann::json::array();
  std::map<std::string, std::vector<double>> stage_samples_;
  std::vector<Eigen::Vector2d> planned_W_, aims_W_;
  std::vector<std::pair<std::string, std::string>> last_panels_png_;
};

/// The odometry frame from above (+x right, +y up, pixels_per_m): the floor memory's cells
/// (free green, obstacle red, unknown grey), the odometry track (red), the plans' waypoints
/// (orange), the aims the memory chose (magenta diamonds), the start (blue) and the goal (cross).
cv::Mat MemoryMapPicture(const FloorMemory& memory, const std::vector<Eigen::Vector2d>& odometry_W,
                         const std::vector<Eigen::Vector2d>& planned_W,
                         const std::vector<Eigen::Vector2d>& aims_W, const Eigen::Vector2d& goal_W,
                         double pixels_per_m);

/// `text` for XML and HTML: &, <, >, " and ' replaced by entities, and control characters other
/// than tab, newline and carriage return (not allowed in XML 1.0) replaced by '?'.
std::string XmlEscape(std::string_view text);

/// report.html of a run: `title`, the `headline` (HTML), a table of the metrics named by
/// `summary_keys`, the `figures` (HTML, may be empty), stage times, and a section per cycle with
/// its panels and facts (metrics["cycle_metrics"]).
std::string RunReportHtml(const nlohmann::json& metrics, const std::string& title,
                          const std::string& headline, const std::vector<std::string>& summary_keys,
                          const std::string& figures);

}  // namespace fbn::robot
