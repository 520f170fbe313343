// The dynamic field against eq. 2.7 and 2.9, closed forms, insulation and the two forms' agreement.
#include "nav/dynamic_field.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "nav/grid_laplacian_solver.h"
#include "nav/trap_maps.h"

namespace fbn::nav {
namespace {

constexpr double kDivergenceTolerance = 1e-8;  // ‖∇·F − S‖/‖S‖, potential form
constexpr double kCurlTolerance = 1e-8;        // potential form, relative to median |F/w|
constexpr double kLeastSquaresDivergenceTolerance = 1e-4;
constexpr double kLeastSquaresCurlTolerance = 1e-3;
constexpr double kCurrentBalanceTolerance_A = 1e-8;
constexpr double kMaxObstacleToFreeCurrent = 1e-3;
constexpr double kFormAgreementTolerance = 1e-3;  // max |ΔF| / max |F|
constexpr double kFormAgreementAroundHoleTolerance = 2e-2;
constexpr double kClosedFormTolerance_V = 1e-9;
constexpr int kMaxMultigridIterations = 20;
constexpr double kJacobiAgreementTolerance_V = 1e-6;  // two solves at relative residual 1e-10
// λ small enough not to bias the series-resistance closed form, large enough to keep the
// least-squares normal equations definite.
constexpr double kTinySmoothness = 1e-12;
constexpr double kLeastSquaresClosedFormTolerance = 1e-6;  // relative

cv::Mat BlockMap(int w, int h) {
  cv::Mat rho(h, w, CV_64FC1, cv::Scalar(1.0));
  cv::Mat(rho, cv::Rect(w / 3, h / 4, w / 6, h / 2)).setTo(0.0);
  // A band of lower (but conducting) conductivity.
  cv::Mat(rho, cv::Rect(2 * w / 3, 0, 2, h)).setTo(0.6);
  return rho;
}

double MaxAbsDifference(const cv::Mat& a, const cv::Mat& b) { return cv::norm(a, b, cv::NORM_INF); }

class BothForms : public ::testing::TestWithParam<FieldForm> {};

TEST_P(BothForms, SatisfiesDivergenceCurlAndInsulation) {
  const cv::Mat rho = BlockMap(40, 30);
  const GridCell source{3, 15}, drain{36, 12};
  DynamicFieldOptions options;
  options.form = GetParam();
  options.least_squares_warm_start = false;  // the paper's form on its own
  const DynamicField field = SolveDynamicField(rho, source, drain, options);
  ASSERT_EQ(field.status, PlanStatus::kOk) << "iterations " << field.iterations;
  const FieldDiagnostics d = DiagnoseField(field, rho, source, drain);
  const bool potential = GetParam() == FieldForm::kPotential;
  std::printf(
      "form %s: iterations %d, div residual %.3g, max curl %.3g, source %.9f A, drain %.9f A, "
      "obstacle/free %.3g\n",
      potential ? "potential" : "least-squares", field.iterations, d.divergence_relative_residual,
      d.max_curl_relative, d.source_current, d.drain_current, d.obstacle_to_free_current);
  EXPECT_LE(d.divergence_relative_residual,
            potential ? kDivergenceTolerance : kLeastSquaresDivergenceTolerance);
  EXPECT_LE(d.max_curl_relative, potential ? kCurlTolerance : kLeastSquaresCurlTolerance);
  EXPECT_NEAR(d.source_current, 1.0,
              potential ? kCurrentBalanceTolerance_A : kLeastSquaresDivergenceTolerance);
  EXPECT_NEAR(d.source_current, d.drain_current,
              potential ? kCurrentBalanceTolerance_A : kLeastSquaresDivergenceTolerance);
  EXPECT_LE(d.obstacle_to_free_current, kMaxObstacleToFreeCurrent);
}

INSTANTIATE_TEST_SUITE_P(DynamicField, BothForms,
                         ::testing::Values(FieldForm::kPotential, FieldForm::kLeastSquares));

// Where the conductor is simply connected the local curl equations fix the field; around a hole
// (an obstacle not touching the border) a circulating current is div- and curl-free at every
// vertex, so the least-squares form leaves it to the smoothness term: a looser tolerance.
double FormDisagreement(const cv::Mat& rho, GridCell source, GridCell drain) {
  DynamicFieldOptions ls;
  ls.form = FieldForm::kLeastSquares;
  ls.least_squares_warm_start = false;
  const DynamicField a = SolveDynamicField(rho, source, drain);
  const DynamicField b = SolveDynamicField(rho, source, drain, ls);
  EXPECT_EQ(a.status, PlanStatus::kOk);
  EXPECT_EQ(b.status, PlanStatus::kOk);
  const double scale = std::max(cv::norm(a.flux_x, cv::NORM_INF), cv::norm(a.flux_y, cv::NORM_INF));
  return std::max(MaxAbsDifference(a.flux_x, b.flux_x), MaxAbsDifference(a.flux_y, b.flux_y)) /
         scale;
}

TEST(DynamicField, FormsAgree) {
  cv::Mat simply_connected(30, 40, CV_64FC1, cv::Scalar(1.0));
  cv::Mat(simply_connected, cv::Rect(15, 0, 4, 20)).setTo(0.0);
  cv::Mat(simply_connected, cv::Rect(28, 0, 2, 30)).setTo(0.6);
  const double simple = FormDisagreement(simply_connected, {3, 5}, {36, 5});
  const double holed = FormDisagreement(BlockMap(40, 30), {3, 15}, {36, 12});
  std::printf("forms: max |dF| / max |F| = %.3g simply connected, %.3g around a hole\n", simple,
              holed);
  EXPECT_LE(simple, kFormAgreementTolerance);
  EXPECT_LE(holed, kFormAgreementAroundHoleTolerance);
}

TEST(DynamicField, CorridorMatchesSeriesResistance) {
  // One row: the unit current crosses every face, φ(source) = Σ 1/w over the faces.
  constexpr int kLength = 50;
  cv::Mat rho(1, kLength, CV_64FC1);
  for (int x = 0; x < kLength; ++x) rho.at<double>(0, x) = 0.5 + 0.5 * (x % 3) / 2.0;
  double resistance = 0.0;
  for (int x = 0; x + 1 < kLength; ++x) {
    const double a = rho.at<double>(0, x), b = rho.at<double>(0, x + 1);
    resistance += (a + b) / (2.0 * a * b);
  }
  for (FieldForm form : {FieldForm::kPotential, FieldForm::kLeastSquares}) {
    DynamicFieldOptions options;
    options.form = form;
    options.least_squares_warm_start = false;
    options.smoothness_lambda = kTinySmoothness;
    const DynamicField f = SolveDynamicField(rho, {0, 0}, {kLength - 1, 0}, options);
    ASSERT_EQ(f.status, PlanStatus::kOk);
    EXPECT_NEAR(f.potential.at<double>(0, 0), resistance,
                kLeastSquaresClosedFormTolerance * resistance);
    for (int x = 0; x + 1 < kLength; ++x) {
      EXPECT_NEAR(f.flux_x.at<double>(0, x), 1.0, kLeastSquaresClosedFormTolerance);
    }
  }
  const DynamicField f = SolveDynamicField(rho, {0, 0}, {kLength - 1, 0});
  EXPECT_NEAR(f.potential.at<double>(0, 0), resistance, kClosedFormTolerance_V);
}

TEST(DynamicField, ThinMazeWallsInsulate) {
  const cv::Mat rho = MakeMaze(12, 12, 1, 1, 7);
  const GridCell source{1, 1}, drain{rho.cols - 2, rho.rows - 2};
  const DynamicField f = SolveDynamicField(rho, source, drain);
  ASSERT_EQ(f.status, PlanStatus::kOk);
  for (int y = 0; y < rho.rows; ++y) {
    for (int x = 0; x + 1 < rho.cols; ++x) {
      if (!IsConducting(rho, {x, y}) || !IsConducting(rho, {x + 1, y})) {
        EXPECT_EQ(f.flux_x.at<double>(y, x), 0.0);
      }
    }
  }
  const FieldDiagnostics d = DiagnoseField(f, rho, source, drain);
  EXPECT_EQ(d.obstacle_to_free_current, 0.0);
  EXPECT_LE(d.divergence_relative_residual, kDivergenceTolerance);
}

TEST(DynamicField, DisconnectedDrainIsNoPath) {
  cv::Mat rho(20, 20, CV_64FC1, cv::Scalar(1.0));
  rho.col(10).setTo(0.0);
  const DynamicField f = SolveDynamicField(rho, {2, 2}, {17, 17});
  EXPECT_EQ(f.status, PlanStatus::kNoPath);
}

TEST(GridLaplacianSolver, MultigridNeedsFewIterationsWhereJacobiNeedsMany) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const auto& [w, h] : {std::pair{160, 120}, std::pair{320, 240}}) {
    cv::Mat rho(h, w, CV_64FC1, cv::Scalar(1.0));
    for (int k = 0; k < w * h / 400; ++k) {
      const int x = static_cast<int>(u(rng) * (w - 8)), y = static_cast<int>(u(rng) * (h - 8));
      cv::Mat(rho, cv::Rect(x, y, 6, 6)).setTo(0.0);
    }
    rho.at<double>(h - 1, w / 2) = 1.0;
    rho.at<double>(h / 4, w / 4) = 1.0;
    const DynamicField mg = SolveDynamicField(rho, {w / 2, h - 1}, {w / 4, h / 4});
    ASSERT_EQ(mg.status, PlanStatus::kOk);
    std::printf("%dx%d: multigrid PCG %d iterations (residual %.2g)\n", w, h, mg.iterations,
                mg.solver_relative_residual);
    EXPECT_LE(mg.iterations, kMaxMultigridIterations);
  }
}

cv::Mat SquaresMap(int w, int h, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> x(0, w - 7), y(0, h - 7);
  cv::Mat rho(h, w, CV_64FC1, cv::Scalar(1.0));
  for (int k = 0; k < w * h / 400; ++k) cv::Mat(rho, cv::Rect(x(rng), y(rng), 6, 6)).setTo(0.0);
  rho.at<double>(h - 1, w / 2) = 1.0;
  rho.at<double>(h / 4, w / 4) = 1.0;
  return rho;
}

// A workspace carries buffers only: solving other grids in between (same, odd and even sizes,
// a no-path case) changes nothing in the next result, bit for bit.
TEST(DynamicField, ReusedWorkspaceGivesTheFreshResult) {
  struct Case {
    cv::Mat rho;
    GridCell source, drain;
  };
  // The size of the first case, other obstacles (and a wall the drain is behind, then not).
  cv::Mat walled = SquaresMap(160, 120, 5);
  walled.col(100).setTo(0.0);
  const std::vector<Case> cases = {
      {SquaresMap(160, 120, 42), {80, 119}, {40, 30}},
      {SquaresMap(37, 23, 7), {18, 22}, {9, 5}},
      {walled, {80, 119}, {140, 30}},
      {walled, {80, 119}, {40, 30}},
      {SquaresMap(160, 120, 42), {80, 119}, {40, 30}},
      {SquaresMap(61, 45, 9), {30, 44}, {15, 11}},
      // Different grids whose solver storage has the same size, (⌈w/2⌉ + 2)·(h + 2) = 484.
      {cv::Mat(20, 40, CV_64FC1, cv::Scalar(1.0)), {20, 19}, {10, 5}},
      {cv::Mat(42, 17, CV_64FC1, cv::Scalar(1.0)), {8, 41}, {4, 10}},
  };
  DynamicFieldWorkspace workspace;
  DynamicField reused;
  for (const Case& c : cases) {
    SolveDynamicField(c.rho, c.source, c.drain, {}, workspace, reused);
    const DynamicField fresh = SolveDynamicField(c.rho, c.source, c.drain);
    ASSERT_EQ(reused.status, fresh.status);
    EXPECT_EQ(reused.iterations, fresh.iterations);
    EXPECT_EQ(cv::norm(reused.potential, fresh.potential, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(reused.flux_x, fresh.flux_x, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(reused.flux_y, fresh.flux_y, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(reused.in_field, fresh.in_field, cv::NORM_INF), 0.0);
  }
}

// The preconditioner changes the path to the solution, not the solution: Jacobi-preconditioned
// CG (the single-precision V-cycle not involved) reaches the same potential.
TEST(GridLaplacianSolver, MultigridAndJacobiReachTheSameSolution) {
  const cv::Mat rho = SquaresMap(61, 45, 9);
  DynamicFieldWorkspace workspace;
  DynamicField field;
  SolveDynamicField(rho, {30, 44}, {15, 11}, {}, workspace, field);
  ASSERT_EQ(field.status, PlanStatus::kOk);
  GridSolverOptions tight;
  tight.relative_tolerance = 1e-10;
  tight.max_iterations = 20000;
  std::vector<double> multigrid, jacobi;
  const GridSolveResult a =
      SolveGridLaplacian(workspace.laplacian, workspace.rhs, multigrid, tight);
  tight.multigrid = false;
  const GridSolveResult b = SolveGridLaplacian(workspace.laplacian, workspace.rhs, jacobi, tight);
  ASSERT_TRUE(a.converged);
  ASSERT_TRUE(b.converged);
  std::printf("61x45: multigrid %d, Jacobi %d iterations\n", a.iterations, b.iterations);
  EXPECT_LT(a.iterations, b.iterations);
  double max_difference_V = 0.0;
  for (size_t i = 0; i < multigrid.size(); ++i) {
    max_difference_V = std::max(max_difference_V, std::abs(multigrid[i] - jacobi[i]));
  }
  EXPECT_LE(max_difference_V, kJacobiAgreementTolerance_V);
}

}  // namespace
}  // namespace fbn::nav
