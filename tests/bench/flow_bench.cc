// Our flow against its peers (OpenCV DIS fast and medium, Farneback) on rendered pairs of the
// paper's room (scenes/paper_room.yaml, the 5 cm sideways move, sensor noise on), one thread,
// at 320×240 and 640×480: time per pair, and accuracy against the exact flow as counters (mean
// and median EPE over visible pixels, median EPE on the floor, the textureless walls' share of
// the mean). BM_FlowThreads times our flow on 1 and 2 of OpenCV's threads (wall time).
// docs/flow.md records a run.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>
#include <utility>

#include <opencv2/core.hpp>

#include "nav/floor_plane.h"
#include "nav/flow.h"
#include "nav/flow_prior.h"
#include "nav/lk_hs_flow.h"
#include "nav/opencv_flow.h"
#include "sim/camera_mount.h"
#include "sim/ground_truth.h"
#include "sim/motion_script.h"
#include "sim/renderer.h"
#include "sim/world.h"

namespace fbn::sim {
namespace {

struct Pair {
  cv::Mat image1, image2, flow_gt, visible, floor, wall, prior;
};

const Pair& RenderedPair(int width_px, int height_px) {
  static std::map<std::pair<int, int>, Pair> cache;
  const auto key = std::make_pair(width_px, height_px);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const Scene scene = LoadScene(FBN_SOURCE_DIR "/scenes/paper_room.yaml");
  Renderer renderer(scene, {.width_px = width_px, .height_px = height_px});
  World world(scene);
  const Eigen::Isometry3d X_WC1_odometry = CameraInWorld(world.odometry_pose(), scene.camera);
  const RenderedFrame before =
      renderer.Render(CameraInWorld(world.ground_truth_pose(), scene.camera), {}, 1);
  RunMotionScript(world, ParseMotionScript("rotate -90deg; translate 0.05; rotate 90deg"));
  const RenderedFrame after =
      renderer.Render(CameraInWorld(world.ground_truth_pose(), scene.camera), {}, 2);
  const Eigen::Isometry3d X_WC2_odometry = CameraInWorld(world.odometry_pose(), scene.camera);
  Pair p;
  p.image1 = before.image;
  p.image2 = after.image;
  p.flow_gt = FlowFromDepth(before.depth_m, renderer.camera(), before.X_WC, after.X_WC);
  const cv::Mat occluded = OcclusionMask(p.flow_gt, before.depth_m, after.depth_m,
                                         renderer.camera(), before.X_WC, after.X_WC);
  p.visible = occluded == kVisible;
  p.floor = p.visible & (before.labels == kLabelFloor);
  p.wall = p.visible & (before.labels == kLabelWall);
  p.prior = nav::FloorPriorFlow(renderer.camera(), nav::FloorPlane::FromCameraPose(X_WC1_odometry),
                                X_WC2_odometry.inverse() * X_WC1_odometry);
  return cache.emplace(key, std::move(p)).first->second;
}

// Methods by index: ours with the floor prior, ours from zero, the peers.
constexpr const char* kMethods[] = {"fbn", "fbn-no-prior", "dis-fast", "dis-medium", "farneback"};

void BM_Flow(benchmark::State& state) {
  cv::setNumThreads(1);
  const std::string method = kMethods[state.range(0)];
  const Pair& pair =
      RenderedPair(static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
  const bool prior = method == "fbn";
  const auto estimator = nav::MakeFlowEstimator(method == "fbn-no-prior" ? "fbn" : method);
  state.SetLabel(method);
  cv::Mat flow;
  for (auto _ : state) {
    flow = estimator->Compute(pair.image1, pair.image2, prior ? &pair.prior : nullptr);
    benchmark::DoNotOptimize(flow.data);
  }
  const nav::FlowError all = nav::CompareFlow(pair.flow_gt, flow, pair.visible);
  const nav::FlowError floor = nav::CompareFlow(pair.flow_gt, flow, pair.floor);
  const nav::FlowError wall = nav::CompareFlow(pair.flow_gt, flow, pair.wall);
  state.counters["mean_epe_px"] = all.mean_epe_px;
  state.counters["median_epe_px"] = all.median_epe_px;
  state.counters["floor_median_epe_px"] = floor.median_epe_px;
  // The textureless walls' share of mean_epe_px (their flow is all smoothness fill-in).
  state.counters["wall_share_epe_px"] = wall.mean_epe_px * static_cast<double>(wall.pixel_count) /
                                        static_cast<double>(all.pixel_count);
}

BENCHMARK(BM_Flow)
    ->ArgNames({"method", "w", "h"})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {320}, {240}})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {640}, {480}})
    ->Unit(benchmark::kMillisecond);

// Our flow with the floor prior on OpenCV's threads (the navigation cycle's setting): wall time
// per pair; the flow is the same bytes for every thread count.
void BM_FlowThreads(benchmark::State& state) {
  const int threads_before = cv::getNumThreads();
  cv::setNumThreads(static_cast<int>(state.range(0)));
  const Pair& pair =
      RenderedPair(static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
  const auto estimator = nav::MakeFlowEstimator("fbn");
  cv::Mat flow;
  for (auto _ : state) {
    flow = estimator->Compute(pair.image1, pair.image2, &pair.prior);
    benchmark::DoNotOptimize(flow.data);
  }
  cv::setNumThreads(threads_before);
}

BENCHMARK(BM_FlowThreads)
    ->ArgNames({"threads", "w", "h"})
    ->ArgsProduct({{1, 2}, {320}, {240}})
    ->ArgsProduct({{1, 2}, {640}, {480}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace fbn::sim

BENCHMARK_MAIN();
