/// Physics speed: the paper-like room (7 × 5 m, walls, ten obstacles in three groups, two of
/// them dynamic), the robot driving a square loop from a motion script. The counter
/// real_time_factor is simulated seconds per wall-clock second (target ≥ 50).

#include <benchmark/benchmark.h>

#include <string>

#include "sim/motion_script.h"
#include "sim/world.h"
#include "tests/sim/world_test_scenes.h"

namespace fbn::sim {
namespace {

void BM_PaperRoomLoop(benchmark::State& state) {
  World world(test::PaperRoomScene());
  const std::string side = "translate " + std::to_string(test::kPaperRoomLoopSide_m) + "; ";
  const std::vector<MotionStep> loop =
      ParseMotionScript(side + "rotate 90deg; " + side + "rotate 90deg; " + side +
                        "rotate 90deg; " + side + "rotate 90deg");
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
