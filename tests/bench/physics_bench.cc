/// Physics speed: the paper's room (scenes/paper_room.yaml: 7 × 5 m, walls, seven boxes in three
/// groups), the robot driving a 1.0 × 0.6 m rectangle in the free floor behind its start, from a
/// motion script, for ever. The counter real_time_factor is simulated seconds per wall-clock
/// second (target ≥ 50).

#include <benchmark/benchmark.h>

#include <string>

#include "sim/motion_script.h"
#include "sim/scene.h"
#include "sim/world.h"

namespace fbn::sim {
namespace {

void BM_PaperRoomLoop(benchmark::State& state) {
  World world(LoadScene(FBN_SOURCE_DIR "/scenes/paper_room.yaml"));
  const std::vector<MotionStep> loop = ParseMotionScript(
      "rotate 90deg; translate 1.0; rotate 90deg; translate 0.6; rotate 90deg; translate 1.0; "
      "rotate 90deg; translate 0.6");
  double simulated_s = 0.0;
  for (auto _ : state) {
    const double start_s = world.time_s();
    const std::vector<MotionStepResult> results = RunMotionScript(world, loop);
    if (results.size() != loop.size() || results.back().outcome != MotionOutcome::kReached) {
      state.SkipWithError("the loop did not complete");
      break;
    }
    simulated_s += world.time_s() - start_s;
    benchmark::DoNotOptimize(world.ground_truth_pose());
  }
  state.counters["real_time_factor"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["steps_per_s"] =
      benchmark::Counter(simulated_s / world.step_s(), benchmark::Counter::kIsRate);
  state.counters["collisions"] = world.collision_count();
}
BENCHMARK(BM_PaperRoomLoop)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace fbn::sim

BENCHMARK_MAIN();
