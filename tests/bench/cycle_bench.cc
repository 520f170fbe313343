// One full FBN cycle at 320x240 in the paper's room (scenes/paper_room.yaml): the two renders of
// the simulated WAT-902A and every navigation stage (flow, motion on the floor, depth, obstacle
// map, enlargement, RCM, planning grid, field and path search). Target: <= 30 ms. Counters give
// each stage's median wall time within the cycle; the physics of the baseline move is not in it
// (physics_bench). BM_Stage/* time each stage alone on the same pair (CPU time, robust to a
// loaded machine): the numbers of docs/run.md's table.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/floor_plane.h"
#include "nav/flow_prior.h"
#include "robot/navigator/navigator.h"
#include "sim/camera_mount.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace fbn::robot {
namespace {

constexpr double kBaseline_m = 0.05;

// The conducting cell of the source's 4-connected region (the planner cuts no corners) farthest
// up the image: a goal the planner must cross the visible floor to reach.
nav::GridCell FarthestReachable(const cv::Mat& grid, nav::GridCell source) {
  cv::Mat conducting;
  cv::compare(grid, nav::kBlockedConductivity, conducting, cv::CMP_GE);
  cv::Mat mask(grid.rows + 2, grid.cols + 2, CV_8UC1, cv::Scalar(0));
  cv::floodFill(conducting, mask, cv::Point(source.x, source.y), 128, nullptr, 0, 0,
                4 | cv::FLOODFILL_MASK_ONLY | (1 << 8));
  for (int y = 0; y < grid.rows; ++y) {
    for (int x = 0; x < grid.cols; ++x) {
      if (mask.at<std::uint8_t>(y + 1, x + 1)) return {x, y};
    }
  }
  return source;
}

/// The navigator's options on the checked map (the defaults) or on the basic map.
NavigatorOptions OptionsFor(bool checked) {
  return checked ? NavigatorOptions{} : NavigatorOptions::ForBasicObstacleMap();
}

/// The paper's room, its first pair's poses and the navigator's stages, as the cycle uses them.
struct Bench {
  Bench() = default;
  explicit Bench(const NavigatorOptions& navigator_options) : options(navigator_options) {}

  sim::Scene scene = sim::LoadScene(FBN_SOURCE_DIR "/scenes/paper_room.yaml");
  sim::Renderer renderer{scene};
  const nav::PinholeCamera& camera = renderer.camera();
  nav::FloorPlane floor_C = nav::FloorPlane::FromCameraPose(sim::CameraInRobot(scene.camera));
  NavigatorOptions options;
  nav::LkHsFlow flow{options.flow};
  nav::ObstacleEnlarger enlarger{camera, floor_C, scene.robot.radius_m + options.clearance_margin_m,
                                 options.enlargement};
  std::unique_ptr<nav::Planner> planner = MakePlannerByName(options.planner);
  Eigen::Isometry3d X_WC1 = sim::CameraInWorld(scene.robot.start, scene.camera);
  Eigen::Isometry3d X_WC2 = sim::CameraInWorld(
      [&] {
        sim::Pose2 pose2 = scene.robot.start;
        pose2.y_m += kBaseline_m;
        return pose2;
      }(),
      scene.camera);

  /// The first pair's record after every stage (the stage benchmarks' inputs).
  CycleRecord Perceived() {
    CycleRecord record;
    record.frame1.image = renderer.Render(X_WC1, {}, 1).image;
    record.frame2.image = renderer.Render(X_WC2, {}, 2).image;
    record.X_C2C1_odometry = X_WC2.inverse() * X_WC1;
    PerceivePair(camera, floor_C, options, flow, enlarger, record);
    return record;
  }
};

// The arguments: OpenCV's thread count (cv::parallel_for_ in the stages and OpenCV's own
// filters; the navigator's stages give the same bytes with any), and the map planned on: 1 the
// checked map of the defaults, 0 the basic map (NavigatorOptions::ForBasicObstacleMap(), whose
// smaller margin also shortens the enlargement's sweeps).
void BM_FullCycle(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(0)));
  Bench b(OptionsFor(state.range(1) != 0));
  std::map<std::string, std::vector<double>> stage_ms;
  std::uint64_t seed = 1;
  nav::PlanStatus status = nav::PlanStatus::kOk;
  for (auto _ : state) {
    CycleRecord record;
    const auto t0 = std::chrono::steady_clock::now();
    record.frame1.image = b.renderer.Render(b.X_WC1, {}, seed++).image;
    record.frame2.image = b.renderer.Render(b.X_WC2, {}, seed++).image;
    record.stage_ms["render"] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    record.X_C2C1_odometry = b.X_WC2.inverse() * b.X_WC1;
    PerceivePair(b.camera, b.floor_C, b.options, b.flow, b.enlarger, record);
    const auto t1 = std::chrono::steady_clock::now();
    const std::optional<nav::GridCell> source =
        SourceCell(record.plan_grid, b.options.source_band, b.options.source_width);
    if (!source) {
      state.SkipWithError("the source does not conduct in the paper's room");
      break;
    }
    const nav::PlanResult plan =
        b.planner->Plan(record.plan_grid, *source, FarthestReachable(record.plan_grid, *source));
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

BENCHMARK(BM_FullCycle)
    ->ArgNames({"threads", "checked"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Args({2, 0})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Each stage alone, on the first pair's record. The renders in real time: llvmpipe draws in its
// own threads.
void BM_StageRenders(benchmark::State& state) {
  cv::setNumThreads(1);
  Bench b;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(b.renderer.Render(b.X_WC1, {}, seed++).image.data);
    benchmark::DoNotOptimize(b.renderer.Render(b.X_WC2, {}, seed++).image.data);
  }
}

void BM_StageFlow(benchmark::State& state) {
  cv::setNumThreads(1);
  Bench b;
  CycleRecord r = b.Perceived();
  for (auto _ : state) {
    r.prior_flow = nav::FloorPriorFlow(b.camera, b.floor_C, r.X_C2C1_odometry);
    r.flow = b.flow.Compute(r.frame1.image, r.frame2.image, &r.prior_flow);
  }
}

void BM_StageMotionAndDepth(benchmark::State& state) {
  cv::setNumThreads(1);
  Bench b;
  CycleRecord r = b.Perceived();
  for (auto _ : state) {
    r.motion = nav::RefineMotionOnFloor(r.flow, b.camera, b.floor_C, r.X_C2C1_odometry,
                                        b.options.floor_motion);
    r.depth =
        nav::DepthFromFlow(r.flow, r.frame1.image, b.camera, r.motion.X_C2C1, b.options.depth);
  }
}

void BM_StageBasicObstacles(benchmark::State& state) {
  cv::setNumThreads(1);
  Bench b;
  CycleRecord r = b.Perceived();
  for (auto _ : state) {
    r.basic_obstacles =
        nav::BasicObstacleMap(r.depth.depth_m, b.camera, b.floor_C, b.options.obstacles);
  }
}

// As PerceivePair with plan_on_checked_obstacles: the basic map, its check against the images
// (with the floor's flow under the refined motion) and the fillings (nav/floor_layer_check.h).
// The larger texture eigenvalue comes with the depth stage's texture test.
void BM_StageCheckedObstacles(benchmark::State& state) {
  cv::setNumThreads(1);
  Bench b;
  CycleRecord r = b.Perceived();
  nav::PairEvidence pair{r.frame1.image, r.frame2.image, r.flow, {}, r.motion.X_C2C1};
  nav::TextureEigenvalue(r.frame1.image, b.options.depth.texture_window_sigma_px,
                         b.options.depth.texture_presmoothing_sigma_px, &pair.larger_eigenvalue);
  for (auto _ : state) {
    r.obstacles =
        nav::ObstacleMapFromPair(r.depth.depth_m, b.camera, b.floor_C, pair, b.options.obstacles,
                                 b.options.floor_layer, &r.basic_obstacles);
  }
}

// The argument as BM_FullCycle's second: the basic map's options enlarge by a smaller radius.
void BM_StageEnlargement(benchmark::State& state) {
  cv::setNumThreads(1);
  Bench b(OptionsFor(state.range(0) != 0));
  CycleRecord r = b.Perceived();
  for (auto _ : state) r.enlarged_obstacles = b.enlarger.Enlarge(r.obstacles);
  state.counters["runs"] = static_cast<double>(b.enlarger.runs());
}

void BM_StageRcm(benchmark::State& state) {
  cv::setNumThreads(1);
  Bench b;
  CycleRecord r = b.Perceived();
  for (auto _ : state) {
    r.conductivity = nav::RelativeConductivityMap(r.enlarged_obstacles, b.options.rcm);
  }
}

void BM_StagePlan(benchmark::State& state) {
  cv::setNumThreads(1);
  Bench b;
  const CycleRecord r = b.Perceived();
  const std::optional<nav::GridCell> source =
      SourceCell(r.plan_grid, b.options.source_band, b.options.source_width);
  if (!source) {
    state.SkipWithError("the source does not conduct in the paper's room");
    return;
  }
  const nav::GridCell goal = FarthestReachable(r.plan_grid, *source);
  for (auto _ : state) {
    benchmark::DoNotOptimize(b.planner->Plan(r.plan_grid, *source, goal).points.data());
  }
}

BENCHMARK(BM_StageRenders)->Name("BM_Stage/renders")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StageFlow)->Name("BM_Stage/flow")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StageMotionAndDepth)->Name("BM_Stage/motion_depth")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StageBasicObstacles)->Name("BM_Stage/obstacles")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StageCheckedObstacles)
    ->Name("BM_Stage/obstacles_checked")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StageEnlargement)
    ->Name("BM_Stage/enlargement")
    ->ArgName("checked")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StageRcm)->Name("BM_Stage/rcm")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StagePlan)->Name("BM_Stage/plan")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace fbn::robot

BENCHMARK_MAIN();
