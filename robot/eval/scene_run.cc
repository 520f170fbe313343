#include "robot/eval/scene_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "nav/flow.h"
#include "robot/eval/artifacts.h"
#include "robot/eval/pictures.h"
#include "robot/navigator/navigator_settings.h"
#include "robot/session/navigation_log.h"
#include "robot/sim_backend/sim_backend.h"
#include "sim/camera_mount.h"
#include "sim/ground_truth.h"
#include "sim/obstacle_score.h"
#include "sim/occupancy_grid.h"
#include "sim/reachability.h"
#include "sim/renderer.h"

namespace fbn::robot {
namespace {

constexpr double kTopDownPixelsPerMetre = 100.0;
constexpr double kTopDownGridResolution_m = 0.01;
constexpr double kOptimalGridResolution_m = 0.02;
/// The navigator aims this fraction of the scene's goal radius, leaving the rest for odometry
/// drift (the scene's expectation is judged on the true pose).
constexpr double kNavigatorGoalRadiusFraction = 0.5;
/// An enclosure memory obstacle cell is supported by the ground truth when its centre lies
/// within this of an obstacle or a wall: half a 4 cm cell, the odometry's drift over a run and
/// the faces' depth error.
constexpr double kEnclosureSupport_m = 0.08;
const cv::Scalar kGroundTruthColour(0, 160, 0);
const cv::Scalar kOdometryColour(0, 0, 220);
const cv::Scalar kPlanColour(0, 140, 255);
const cv::Scalar kAimColour(200, 0, 200);
/// The floor memory's cells over the top-down map: free floor tinted green, obstacles red.
const cv::Vec3b kMemoryFreeColour(150, 230, 150);
const cv::Vec3b kMemoryObstacleColour(60, 60, 230);
constexpr double kMemoryTint = 0.5;
/// The enclosure memory's obstacle cells that no obstacle of the ground truth supports.
const cv::Scalar kUnsupportedColour(0, 140, 255);

// The pixels of the top-down picture (grid's frame, pixels_per_m) that show the memory cell
// centred at centre_W, clipped to the picture.
cv::Rect MemoryCellRect(const cv::Mat& topdown, const sim::OccupancyGrid& grid,
                        const FloorMemory& memory, const Eigen::Vector2d& centre_W,
                        double pixels_per_m) {
  const Eigen::Vector2d lo = centre_W.array() - 0.5 * memory.options().cell_m;
  const Eigen::Vector2d hi = lo.array() + memory.options().cell_m;
  const cv::Rect r(cv::Point(static_cast<int>((lo.x() - grid.x_min_m) * pixels_per_m),
                             static_cast<int>((grid.y_max_m - hi.y()) * pixels_per_m)),
                   cv::Point(static_cast<int>((hi.x() - grid.x_min_m) * pixels_per_m),
                             static_cast<int>((grid.y_max_m - lo.y()) * pixels_per_m)));
  return r & cv::Rect(0, 0, topdown.cols, topdown.rows);
}

// Tints the top-down picture (grid's frame, pixels_per_m) with the floor memory's states; the
// memory is in the odometry frame, which starts at the scene's start pose (drift shows as an
// offset from the true obstacles).
void DrawFloorMemory(cv::Mat& topdown, const sim::OccupancyGrid& grid, const FloorMemory& memory,
                     double pixels_per_m) {
  const cv::Mat& states = memory.states();
  for (int y = 0; y < states.rows; ++y) {
    for (int x = 0; x < states.cols; ++x) {
      const auto state = static_cast<FloorCellState>(states.at<std::uint8_t>(y, x));
      if (state == FloorCellState::kUnknown) continue;
      const cv::Rect cell =
          MemoryCellRect(topdown, grid, memory, memory.CentreOf({x, y}), pixels_per_m);
      if (cell.empty()) continue;
      const cv::Vec3b tint =
          state == FloorCellState::kFree ? kMemoryFreeColour : kMemoryObstacleColour;
      cv::Mat roi = topdown(cell);
      cv::addWeighted(roi, 1.0 - kMemoryTint, cv::Mat(roi.size(), roi.type(), cv::Scalar(tint)),
                      kMemoryTint, 0.0, roi);
    }
  }
}

/// The camera, keeping the ground truth of every frame it hands out.
class RecordingCamera final : public Camera {
 public:
  explicit RecordingCamera(SimBackend& backend) : backend_(backend) {}
  GrabResult Grab() override {
    GrabResult g = backend_.camera().Grab();
    if (g.status.ok()) frames_.push_back(backend_.last_frame());
    return g;
  }
  const nav::PinholeCamera& model() const override { return backend_.camera().model(); }
  HalClock clock() const override { return backend_.camera().clock(); }
  const std::vector<sim::RenderedFrame>& frames() const { return frames_; }

 private:
  SimBackend& backend_;
  std::vector<sim::RenderedFrame> frames_;
};

/// Ground-truth scores of one imaging cycle. The obstacle map is scored as the obstacle stage's
/// bounds are (sim/obstacle_score.h: within kObstacleScoringRange_m, a 2 px band at label
/// boundaries left out, obstacles lower than 5 cm left out), and on every pixel within range.
nlohmann::json ScoreCycle(const CycleRecord& record, const sim::RenderedFrame& f1,
                          const sim::RenderedFrame& f2, const nav::PinholeCamera& camera,
                          const sim::Scene& scene) {
  const cv::Mat flow_gt = sim::FlowFromDepth(f1.depth_m, camera, f1.X_WC, f2.X_WC);
  const cv::Mat visible = sim::OcclusionMask(flow_gt, f1.depth_m, f2.depth_m, camera, f1.X_WC,
                                             f2.X_WC) == sim::kVisible;
  const nav::FlowError all = nav::CompareFlow(flow_gt, record.flow, visible);
  const nav::FlowError floor =
      nav::CompareFlow(flow_gt, record.flow, visible & (f1.labels == sim::kLabelFloor));

  std::vector<double> depth_errors;
  for (int l = 0; l < camera.height_px(); ++l) {
    for (int k = 0; k < camera.width_px(); ++k) {
      const float z_gt = f1.depth_m.at<float>(l, k);
      if (z_gt <= 0.0f || z_gt > kObstacleScoringRange_m) continue;
      const float z = record.depth.depth_m.at<float>(l, k);
      if (z > 0.0f) depth_errors.push_back(std::abs(z - z_gt) / z_gt);
    }
  }
  const sim::ObstacleScore score = sim::ScoreObstacleMap(
      record.obstacles, f1.labels, f1.depth_m, scene, {.range_m = kObstacleScoringRange_m});
  const sim::ObstacleScore every_pixel = sim::ScoreObstacleMap(
      record.obstacles, f1.labels, f1.depth_m, scene,
      {.range_m = kObstacleScoringRange_m, .band_px = 0, .min_obstacle_height_m = 0.0});
  const Eigen::Isometry3d X_C2C1_truth = f2.X_WC.inverse() * f1.X_WC;
  const double rotation_error_rad =
      Eigen::AngleAxisd(X_C2C1_truth.rotation().transpose() * record.motion.X_C2C1.rotation())
          .angle();
  const double translation_error_m =
      (X_C2C1_truth.translation() - record.motion.X_C2C1.translation()).norm();
  return {{"flow_epe_median_px", NumberOrNull(all.median_epe_px)},
          {"flow_epe_mean_px", NumberOrNull(all.mean_epe_px)},
          {"floor_flow_epe_median_px", NumberOrNull(floor.median_epe_px)},
          {"depth_error_median", NumberOrNull(Median(depth_errors))},
          {"obstacle_precision", NumberOrNull(score.precision())},
          {"obstacle_recall", NumberOrNull(score.recall())},
          {"obstacle_precision_every_pixel", NumberOrNull(every_pixel.precision())},
          {"obstacle_recall_every_pixel", NumberOrNull(every_pixel.recall())},
          {"motion_refined", record.motion.refined},
          {"motion_rotation_error_rad", rotation_error_rad},
          {"motion_translation_error_m", translation_error_m}};
}

std::string ReportHtml(const nlohmann::json& metrics) {
  const bool success = metrics["success"].get<bool>();
  std::ostringstream headline, figures;
  headline << "<p class=\"" << (success ? "ok" : "bad") << "\">"
           << (success ? "Goal reached" : "Goal not reached") << ": "
           << XmlEscape(metrics["outcome"].get<std::string>()) << ", "
           << metrics["cycles"].get<int>() << " cycles, " << metrics["collisions"].get<int>()
           << " collisions, " << metrics["bumps"].get<int>() << " bumps.</p>";
  figures << "<div class=\"maps\"><figure><h2>Top-down</h2><img src=\"topdown.png\" "
             "alt=\"top-down map\"><figcaption>Ground truth green, odometry red, plans orange; the "
             "floor memory at the end (free green, obstacles red).</figcaption></figure>\n"
          << "<figure><h2>Enclosure memory</h2><img src=\"enclosure.png\" alt=\"enclosure "
             "memory\"><figcaption>At the end: free green, obstacles red, obstacles no true "
             "obstacle supports orange. "
          << metrics["enclosure_obstacle_cells"].get<int>() << " obstacle cells, "
          << metrics["enclosure_unsupported_cells"].get<int>()
          << " unsupported; the goal enclosed on the supported cells alone: "
          << (metrics["enclosed_on_supported_cells"].get<bool>() ? "yes" : "no")
          << ".</figcaption></figure></div>\n";
  const std::string title = metrics["scene"].get<std::string>() + " — planner " +
                            metrics["planner"].get<std::string>() + " on the " +
                            metrics["obstacle_map"].get<std::string>() + " obstacle map";
  return RunReportHtml(
      metrics, title, headline.str(),
      {"final_distance_to_goal_m", "path_length_m", "optimal_length_m", "flow_epe_median_px",
       "depth_error_median", "obstacle_precision", "obstacle_recall", "wall_time_s"},
      figures.str());
}

}  // namespace

double OptimalPathLength_m(const sim::Scene& scene, double resolution_m) {
  return sim::FindGroundTruthPath(scene, {.resolution_m = resolution_m}).length_m;
}

nlohmann::json RunScene(const sim::Scene& scene, const SceneRunOptions& options, OutputDir& out) {
  const auto wall_start = std::chrono::steady_clock::now();
  SimBackend backend(scene);
  RecordingCamera camera(backend);
  std::vector<Eigen::Vector2d> truth_W;
  TrackingRobot robot(backend.robot(), [&] {
    const sim::Pose2 gt = backend.world().ground_truth_pose();
    truth_W.emplace_back(gt.x_m, gt.y_m);
  });
  NavigatorOptions nav_options = options.navigator;
  nav_options.goal_radius_m = kNavigatorGoalRadiusFraction * scene.expect.goal_radius_m;
  nav_options.max_cycles = scene.expect.max_cycles;
  Navigator navigator(camera, robot, {sim::CameraInRobot(scene.camera), scene.robot.radius_m},
                      nav_options);
  const nav::PinholeCamera& model = camera.model();

  NavigationLog log(&out, model, navigator.options().plan_downsample, options.panels);
  std::vector<double> epe, depth_error, precision, recall, precision_every_pixel,
      recall_every_pixel;
  const NavigationResult result = navigator.Run(scene.goal_W, [&](const CycleRecord& record) {
    nlohmann::json& c = log.Add(record);
    if (!record.frame2.image.empty()) {
      const std::vector<sim::RenderedFrame>& frames = camera.frames();
      c.update(ScoreCycle(record, frames[frames.size() - 2], frames.back(), model, scene));
      auto add = [&](std::vector<double>& v, const char* key) {
        if (c[key].is_number()) v.push_back(c[key].get<double>());
      };
      add(epe, "flow_epe_median_px");
      add(depth_error, "depth_error_median");
      add(precision, "obstacle_precision");
      add(recall, "obstacle_recall");
      add(precision_every_pixel, "obstacle_precision_every_pixel");
      add(recall_every_pixel, "obstacle_recall_every_pixel");
    }
    if (options.progress) options.progress(CycleLine(record));
  });

  const sim::Pose2 final_truth = backend.world().ground_truth_pose();
  const double final_distance_m =
      (Eigen::Vector2d(final_truth.x_m, final_truth.y_m) - scene.goal_W).norm();
  const bool goal_reached = final_distance_m <= scene.expect.goal_radius_m;
  const int collisions = backend.world().collision_count();
  const double optimal_m = OptimalPathLength_m(scene, kOptimalGridResolution_m);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  const sim::OccupancyGrid grid = sim::MakeOccupancyGrid(scene, kTopDownGridResolution_m);
  const cv::Mat bare_topdown = DrawTopDown(scene, grid, {}, kTopDownPixelsPerMetre);
  cv::Mat topdown = DrawTopDown(scene, grid,
                                {{truth_W, kGroundTruthColour, "ground truth", 4},
                                 {robot.odometry_W(), kOdometryColour, "odometry", 2},
                                 {log.planned_W(), kPlanColour, "plan waypoints", 1}},
                                kTopDownPixelsPerMetre);
  DrawFloorMemory(topdown, grid, navigator.floor_memory(), kTopDownPixelsPerMetre);
  for (const Eigen::Vector2d& a : log.aims_W()) {
    const cv::Point p(static_cast<int>((a.x() - grid.x_min_m) * kTopDownPixelsPerMetre),
                      static_cast<int>((grid.y_max_m - a.y()) * kTopDownPixelsPerMetre));
    cv::drawMarker(topdown, p, kAimColour, cv::MARKER_DIAMOND, 10, 2);
  }
  WriteImage(out, "topdown.png", topdown);

  // The enclosure memory's obstacle cells against the ground truth, and whether the verdict
  // "enclosed" still holds on the supported cells alone (a no_path resting on false obstacles
  // would be unsound).
  const sim::OccupancyGrid support =
      sim::MakeOccupancyGrid(scene, kOptimalGridResolution_m, kEnclosureSupport_m);
  int enclosure_cells = 0;
  std::vector<Eigen::Vector2d> unsupported_W;
  const FloorMemory& enclosure = navigator.enclosure_memory();
  const FloorMemory supported = enclosure.KeepingObstacles([&](const Eigen::Vector2d& p_W) {
    ++enclosure_cells;
    const Eigen::Vector2i c = support.CellOf(p_W);
    const bool ok = !support.Contains(c) || support.IsOccupied(c);
    if (!ok) unsupported_W.push_back(p_W);
    return ok;
  });
  cv::Mat enclosure_picture = bare_topdown.clone();
  DrawFloorMemory(enclosure_picture, grid, enclosure, kTopDownPixelsPerMetre);
  for (const Eigen::Vector2d& p_W : unsupported_W) {
    enclosure_picture(MemoryCellRect(enclosure_picture, grid, enclosure, p_W,
                                     kTopDownPixelsPerMetre)) = kUnsupportedColour;
  }
  WriteImage(out, "enclosure.png", enclosure_picture);
  const nav::Pose2 last = robot.odometry_pose();
  const bool enclosed_on_supported =
      navigator.JudgeEnclosureOf(supported, {last.x_m, last.y_m}, scene.goal_W) ==
      MemoryVerdict::kEnclosed;

  nlohmann::json metrics = log.Metrics(result, robot, wall_s);
  metrics.update(
      {{"scene", scene.name},
       {"planner", nav_options.planner},
       {"obstacle_map", nav_options.plan_on_checked_obstacles ? "checked" : "basic"},
       {"navigator_settings", NavigatorSettingsJson(nav_options)},
       {"success", goal_reached && collisions == 0},
       {"goal_reached", goal_reached},
       {"no_path_reported", result.outcome == NavigationOutcome::kNoPath},
       {"enclosure_obstacle_cells", enclosure_cells},
       {"enclosure_unsupported_cells", static_cast<int>(unsupported_W.size())},
       {"enclosed_on_supported_cells", enclosed_on_supported},
       {"final_distance_to_goal_m", final_distance_m},
       {"final_pose_error_m", std::hypot(result.final_pose_W.x_m - final_truth.x_m,
                                         result.final_pose_W.y_m - final_truth.y_m)},
       {"final_odometry_error_m", std::hypot(robot.odometry_pose().x_m - final_truth.x_m,
                                             robot.odometry_pose().y_m - final_truth.y_m)},
       {"collisions", collisions},
       {"path_length_m", PolylineLength_m(truth_W)},
       {"optimal_length_m", optimal_m >= 0.0 ? nlohmann::json(optimal_m) : nullptr},
       {"simulated_time_s", backend.world().time_s()},
       {"flow_epe_median_px", NumberOrNull(Median(epe))},
       {"depth_error_median", NumberOrNull(Median(depth_error))},
       {"obstacle_precision", NumberOrNull(Median(precision))},
       {"obstacle_recall", NumberOrNull(Median(recall))},
       {"obstacle_precision_every_pixel", NumberOrNull(Median(precision_every_pixel))},
       {"obstacle_recall_every_pixel", NumberOrNull(Median(recall_every_pixel))},
       {"final_ground_truth_W", Pose2Json(final_truth)}});
  WriteJson(out, "metrics.json", metrics);
  WriteText(out, "report.html", ReportHtml(metrics));
  return metrics;
}

}  // namespace fbn::robot
