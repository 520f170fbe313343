/// Planner speed, one thread: the dynamic field (field solve + path search) in both forms
/// against A*, the harmonic and the potential-field planners on the same image-sized grid: a
/// free floor with seeded square obstacles (6 × 6 cells, one per 400 cells), the source at the
/// lower middle of the image, the drain a quarter in from the top-left. Targets for the default
/// (potential form): ≤ 5 ms at 160 × 120, ≤ 20 ms at 320 × 240. Each planner object is reused
/// across iterations, as the navigation loop reuses it frame after frame (the dynamic field
/// planner keeps its solver workspace).

#include <benchmark/benchmark.h>

#include <random>

#include "nav/astar_planner.h"
#include "nav/dynamic_field.h"
#include "nav/dynamic_field_planner.h"
#include "nav/harmonic_planner.h"
#include "nav/potential_field_planner.h"

namespace fbn::nav {
namespace {

constexpr int kObstacleSide_cells = 6;
constexpr int kCellsPerObstacle = 400;
constexpr std::uint32_t kSeed = 42;

struct Scenario {
  cv::Mat rho;
  GridCell start, goal;
};

Scenario ImageScenario(int w, int h) {
  Scenario s{cv::Mat(h, w, CV_64FC1, cv::Scalar(1.0)), {w / 2, h - 1}, {w / 4, h / 4}};
  std::mt19937 rng(kSeed);
  std::uniform_int_distribution<int> x(0, w - kObstacleSide_cells - 1),
      y(0, h - kObstacleSide_cells - 1);
  for (int k = 0; k < w * h / kCellsPerObstacle; ++k) {
    cv::Mat(s.rho, cv::Rect(x(rng), y(rng), kObstacleSide_cells, kObstacleSide_cells)).setTo(0.0);
  }
  s.rho.at<double>(s.start.y, s.start.x) = 1.0;
  s.rho.at<double>(s.goal.y, s.goal.x) = 1.0;
  return s;
}

void Run(benchmark::State& state, const Planner& planner) {
  const Scenario s =
      ImageScenario(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  PlanResult r;
  for (auto _ : state) {
    r = planner.Plan(s.rho, s.start, s.goal);
    benchmark::DoNotOptimize(r.points.data());
  }
  if (r.status != PlanStatus::kOk) state.SkipWithError("no plan");
  state.counters["length_cells"] = r.length_cells;
  state.counters["iterations"] = r.solver_iterations;
}

void BM_DynamicFieldPotential(benchmark::State& state) { Run(state, DynamicFieldPlanner()); }

void BM_DynamicFieldLeastSquares(benchmark::State& state) {
  DynamicFieldPlannerOptions options;
  options.field.form = FieldForm::kLeastSquares;
  Run(state, DynamicFieldPlanner(options));
}

// From zero, as the paper solves it (160 × 120 only: it needs thousands of iterations).
void BM_DynamicFieldLeastSquaresCold(benchmark::State& state) {
  DynamicFieldPlannerOptions options;
  options.field.form = FieldForm::kLeastSquares;
  options.field.least_squares_warm_start = false;
  Run(state, DynamicFieldPlanner(options));
}

void BM_AStar(benchmark::State& state) { Run(state, AStarPlanner()); }
void BM_Harmonic(benchmark::State& state) { Run(state, HarmonicPlanner()); }
void BM_PotentialField(benchmark::State& state) {
  const Scenario s =
      ImageScenario(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const PotentialFieldPlanner planner;
  for (auto _ : state) benchmark::DoNotOptimize(planner.Plan(s.rho, s.start, s.goal).status);
}

// The field solve alone (no path search), potential form, reusing one workspace as the planner
// does.
void BM_FieldSolvePotential(benchmark::State& state) {
  const Scenario s =
      ImageScenario(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  DynamicFieldWorkspace workspace;
  DynamicField field;
  for (auto _ : state) {
    SolveDynamicField(s.rho, s.start, s.goal, {}, workspace, field);
    benchmark::DoNotOptimize(field.iterations);
  }
  state.counters["iterations"] = field.iterations;
}

// The same with a fresh workspace per solve (allocation and first-touch of every buffer).
void BM_FieldSolvePotentialFreshWorkspace(benchmark::State& state) {
  const Scenario s =
      ImageScenario(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  for (auto _ : state) {
    benchmark::DoNotOptimize(SolveDynamicField(s.rho, s.start, s.goal).iterations);
  }
}

#define FBN_IMAGE_SIZES Args({160, 120})->Args({320, 240})->Unit(benchmark::kMillisecond)
BENCHMARK(BM_DynamicFieldPotential)->FBN_IMAGE_SIZES;
BENCHMARK(BM_FieldSolvePotential)->FBN_IMAGE_SIZES;
BENCHMARK(BM_FieldSolvePotentialFreshWorkspace)->FBN_IMAGE_SIZES;
BENCHMARK(BM_DynamicFieldLeastSquares)->FBN_IMAGE_SIZES;
BENCHMARK(BM_DynamicFieldLeastSquaresCold)->Args({160, 120})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AStar)->FBN_IMAGE_SIZES;
BENCHMARK(BM_Harmonic)->FBN_IMAGE_SIZES;
BENCHMARK(BM_PotentialField)->FBN_IMAGE_SIZES;

}  // namespace
}  // namespace fbn::nav

BENCHMARK_MAIN();
