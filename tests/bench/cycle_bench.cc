// One full FBN cycle at 320x240 in the paper's room (scenes/paper_room.yaml): the two renders of
// the simulated WAT-902A and every navigation stage (flow, motion on the floor, depth, obstacle
// map, enlargement, RCM, planning grid, field and path search). Target: <= 30 ms. Counters give
// each stage's median share; the physics of the baseline move is not in it (physics_bench).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/floor_plane.h"
#include "robot/navigator.h"
#include "sim/camera_mount.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace fbn::robot {
namespace {

constexpr double kBaseline_m = 0.05;

// The conducting cell of the source's region farthest up the image: a goal the planner must
// cross the visible floor to reach.
nav::GridCell FarthestReachable(const cv::Mat& grid, nav::GridCell source) {
  cv::Mat conducting;
  cv::compare(grid, nav::kBlockedConductivity, conducting, cv::CMP_GE);
  cv::Mat mask(grid.rows + 2, grid.cols + 2, CV_8UC1, cv::Scalar(0));
  cv::floodFill(conducting, mask, cv::Point(source.x, source.y), 128, nullptr, 0, 0,
                8 | cv::FLOODFILL_MASK_ONLY | (1 << 8));
  for (int y = 0; y < grid.rows; ++y) {
    for (int x = 0; x < grid.cols; ++x) {
      if (mask.at<std::uint8_t>(y + 1, x + 1)) return {x, y};
    }
  }
  return source;
}

void BM_FullCycle(benchmark::State& state) {
  cv::setNumThreads(1);
  const sim::Scene scene = sim::LoadScene(FBN_SOURCE_DIR "/scenes/paper_room.yaml");
  sim::Renderer renderer(scene);
  const nav::PinholeCamera& camera = renderer.camera();
  const Eigen::Isometry3d X_BC = sim::CameraInRobot(scene.camera);
  const nav::FloorPlane floor_C = nav::FloorPlane::FromCameraPose(X_BC);
  const NavigatorOptions options;
  nav::LkHsFlow flow(options.flow);
  const std::unique_ptr<nav::Planner> planner = MakePlannerByName(options.planner);
  sim::Pose2 pose1 = scene.robot.start;
  sim::Pose2 pose2 = pose1;
  pose2.y_m += kBaseline_m;
  const Eigen::Isometry3d X_WC1 = sim::CameraInWorld(pose1, scene.camera);
  const Eigen::Isometry3d X_WC2 = sim::CameraInWorld(pose2, scene.camera);

  std::map<std::string, std::vector<double>> stage_ms;
  std::uint64_t seed = 1;
  nav::PlanStatus status = nav::PlanStatus::kOk;
  for (auto _ : state) {
    CycleRecord record;
    const auto t0 = std::chrono::steady_clock::now();
    record.frame1.image = renderer.Render(X_WC1, {}, seed++).image;
    record.frame2.image = renderer.Render(X_WC2, {}, seed++).image;
    record.stage_ms["render"] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    record.X_C2C1_odometry = X_WC2.inverse() * X_WC1;
    PerceivePair(camera, floor_C, scene.robot.radius_m + options.clearance_margin_m, options, flow,
                 record);
    const auto t1 = std::chrono::steady_clock::now();
    const std::optional<nav::GridCell> source =
        SourceCell(record.plan_grid, options.source_band, options.source_width);
    if (!source) {
      state.SkipWithError("the source does not conduct in the paper's room");
      break;
    }
    const nav::PlanResult plan =
        planner->Plan(record.plan_grid, *source, FarthestReachable(record.plan_grid, *source));
    status = plan.status;
    record.stage_ms["plan"] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    benchmark::DoNotOptimize(plan.points.data());
    for (const auto& [stage, ms] : record.stage_ms) stage_ms[stage].push_back(ms);
  }
  if (status != nav::PlanStatus::kOk) state.SkipWithError("the plan failed in the paper's room");
  for (auto& [stage, samples] : stage_ms) {
    std::nth_element(samples.begin(), samples.begin() + samples.size() / 2, samples.end());
    state.counters[stage + "_ms"] = samples[samples.size() / 2];
  }
}

BENCHMARK(BM_FullCycle)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace fbn::robot

BENCHMARK_MAIN();
