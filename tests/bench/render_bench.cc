// Full frames of the simulated WAT-902A in the paper's room (scenes/paper_room.yaml): draw, read
// back image + depth + labels, add sensor noise. Wall-clock time (llvmpipe renders in its own
// threads). Target: >= 500 frames/s at 320x240.

#include <benchmark/benchmark.h>

#include <ctime>

#include "sim/camera_mount.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace fbn::sim {
namespace {

void BM_RenderFrame(benchmark::State& state) {
  Scene scene = LoadScene(FBN_SOURCE_DIR "/scenes/paper_room.yaml");
  if (state.range(3) == 0) scene.noise.image_sigma = 0.0;
  Renderer renderer(scene, {.width_px = static_cast<int>(state.range(0)),
                            .height_px = static_cast<int>(state.range(1)),
                            .max_anisotropy = static_cast<double>(state.range(2))});
  state.SetLabel(renderer.gl_renderer());
  // Walk the robot forward a little each frame, so no two frames are the same.
  Pose2 pose = scene.robot.start;
  std::uint64_t seed = 1;
  const std::clock_t cpu_start = std::clock();
  for (auto _ : state) {
    pose.x_m = scene.robot.start.x_m + 0.001 * static_cast<double>(seed % 1000);
    RenderedFrame frame = renderer.Render(CameraInWorld(pose, scene.camera), {}, seed++);
    benchmark::DoNotOptimize(frame.image.data);
    benchmark::ClobberMemory();
  }
  // Process CPU time (all threads, llvmpipe's included) per frame: 2000 / cpu_ms_per_frame
  // bounds the frame rate two idle cores could reach, whatever else the machine is running.
  const double cpu_ms = 1000.0 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  state.counters["cpu_ms_per_frame"] = cpu_ms / static_cast<double>(state.iterations());
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Arguments: width, height, anisotropic filtering cap, sensor noise on (1) or off (0).
BENCHMARK(BM_RenderFrame)
    ->ArgNames({"w", "h", "aniso", "noise"})
    ->Args({320, 240, 1, 1})
    ->Args({320, 240, 1, 0})
    ->Args({320, 240, 4, 1})
    ->Args({320, 240, 16, 1})
    ->Args({640, 480, 1, 1})
    ->Args({640, 480, 4, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace fbn::sim

BENCHMARK_MAIN();
