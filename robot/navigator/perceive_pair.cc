// Perceive a pair: image one, the baseline move, image two, and the stages from flow to the
// planning grid (PerceivePair).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "nav/flow_prior.h"
#include "nav/pose2.h"
#include "nav/row_ranges.h"
#include "robot/navigator/navigator_impl.h"

namespace fbn::robot {
namespace {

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

Navigator::Impl::Step Navigator::Impl::PerceiveCycle(CycleRecord& record, nav::Pose2& pose1_W) {
  Clock::time_point t = Clock::now();
  const double baseline_m = ChooseBaseline(record);
  GrabResult g1 = GrabView(std::nullopt);
  if (!g1.status.ok()) return Faulted(record, g1.status);
  record.frame1 = g1.frame;
  record.view_quality = nav::MeasureViewQuality(record.frame1.image, options.view_quality);
  pose1_W = Pose();
  estimate.Begin(robot.odometry_pose());
  if (const Step s = DriveBaseline(baseline_m, record); Ends(s)) return s;
  GrabResult g2 = GrabView(g1.frame.timestamp_s);
  if (!g2.status.ok()) return Faulted(record, g2.status);
  record.frame2 = g2.frame;
  const nav::Pose2 pose2_W = Pose();
  record.stage_ms["capture"] = MillisecondsSince(t);

  const Eigen::Isometry3d X_WC1 = nav::RobotInWorld(pose1_W) * setup.X_BC;
  const Eigen::Isometry3d X_WC2 = nav::RobotInWorld(pose2_W) * setup.X_BC;
  record.X_C2C1_odometry = X_WC2.inverse() * X_WC1;
  PerceivePair(camera.model(), floor_C, options, flow, enlarger, record);
  if (record.motion.refined) {
    record.pose_fusion = estimate.FuseIncrement(
        robot.odometry_pose(), RobotMotionOfCamera(record.motion.X_C2C1, setup.X_BC),
        options.pose_correction.visual_translation_sigma_m,
        options.pose_correction.visual_rotation_sigma_rad);
  }
  return GoOn();
}

double Navigator::Impl::ChooseBaseline(CycleRecord& record) {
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

GrabResult Navigator::Impl::GrabView(std::optional<double> first_view_s) {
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
}  // namespace fbn::robot
