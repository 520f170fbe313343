// The CLG solver itself: CG meets its residual, energies do not increase, a pure translation of
// a synthetic texture is recovered, the result does not depend on the thread count; options and
// inputs are checked at the door.
#include "nav/lk_hs_flow.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "nav/flow.h"
#include "nav/opencv_flow.h"
#include "tests/nav/scoped_threads.h"

namespace fbn::nav {
namespace {

constexpr int kSize_px = 128;
constexpr int kBorder_px = 12;  // pixels near the edge see texture leave the image
constexpr double kMaxTranslationEpe_px = 0.02;
constexpr double kCgTolerance = 1e-4;
/// The true residual may exceed CG's recursive one by float rounding.
constexpr double kResidualSlack = 3.0;
/// Relative slack on energy comparisons (float sums).
constexpr double kEnergyRelTol = 1e-6;
/// Image-edge weights of the tests: contrast c, least weight, and a step far above c (0…1 scale).
constexpr double kEdgeContrast = 0.04;
constexpr double kEdgeMinWeight = 0.05;
constexpr double kStepContrast = 0.2;
/// The multigrid preconditioner must cut CG's iterations at least this much (the reason for it).
constexpr int kMinMultigridIterationRatio = 3;

/// A smooth texture of size_px × size_px, a seeded sum of sinusoids sampled at (k − dx, l − dy):
/// image 2 of a pure translation by (dx, dy) is exactly Texture(dx, dy) when image 1 is
/// Texture(0, 0).
cv::Mat Texture(double dx, double dy, std::uint64_t seed = 42, int size_px = kSize_px) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> period(6.0, 32.0), angle(0.0, 2.0 * M_PI),
      amplitude(5.0, 20.0);
  struct Wave {
    double kx, ky, phase, amp;
  };
  std::vector<Wave> waves;
  for (int i = 0; i < 24; ++i) {
    const double f = 2.0 * M_PI / period(rng), a = angle(rng);
    waves.push_back({f * std::cos(a), f * std::sin(a), angle(rng), amplitude(rng)});
  }
  cv::Mat image(size_px, size_px, CV_32FC1);
  for (int l = 0; l < size_px; ++l) {
    for (int k = 0; k < size_px; ++k) {
      double g = 128.0;
      for (const Wave& w : waves)
        g += w.amp / 4.0 * std::sin(w.kx * (k - dx) + w.ky * (l - dy) + w.phase);
      image.at<float>(l, k) = static_cast<float>(g);
    }
  }
  return image;
}

cv::Mat UniformFlow(double u, double v) {
  return cv::Mat(kSize_px, kSize_px, CV_32FC2, cv::Scalar(u, v));
}

cv::Mat InteriorMask() {
  cv::Mat mask = cv::Mat::zeros(kSize_px, kSize_px, CV_8UC1);
  mask(cv::Rect(kBorder_px, kBorder_px, kSize_px - 2 * kBorder_px, kSize_px - 2 * kBorder_px)) = 1;
  return mask;
}

TEST(LkHsFlow, RecoversPureTranslation) {
  constexpr double kDx = 2.3, kDy = -1.4;
  LkHsFlow flow;
  const cv::Mat result = flow.Compute(Texture(0, 0), Texture(kDx, kDy));
  const FlowError e = CompareFlow(UniformFlow(kDx, kDy), result, InteriorMask());
  EXPECT_LE(e.mean_epe_px, kMaxTranslationEpe_px);
  EXPECT_GT(e.pixel_count, 0);
}

TEST(LkHsFlow, ZeroMotionGivesZeroFlow) {
  LkHsFlow flow;
  const cv::Mat image = Texture(0, 0);
  const FlowError e = CompareFlow(UniformFlow(0, 0), flow.Compute(image, image));
  EXPECT_LE(e.mean_epe_px, kMaxTranslationEpe_px);
}

/// The widths of the levels a flow solved, coarsest first, one entry per level.
std::vector<int> SolvedLevelWidths(const LkHsFlow& flow) {
  std::vector<int> widths;
  for (const WarpReport& w : flow.last_report().warps) {
    if (widths.empty() || widths.back() != w.width_px) widths.push_back(w.width_px);
  }
  return widths;
}

// With a guess the pyramid stops at guided_min_level_width_px; without one it goes on down to
// kMinPyramidSide_px (or pyramid_levels). Either way a translation of 2.3, −1.4 px is recovered:
// from a guess 1 px off in each component, and from zero.
TEST(LkHsFlow, GuessLimitsThePyramidToGuidedWidth) {
  constexpr double kDx = 2.3, kDy = -1.4;
  constexpr int kGuidedWidth_px = kSize_px / 4;
  LkHsFlowOptions options;
  options.guided_min_level_width_px = kGuidedWidth_px;
  LkHsFlow flow(options);
  const cv::Mat guess = UniformFlow(kDx - 1.0, kDy + 1.0);
  const cv::Mat guided = flow.Compute(Texture(0, 0), Texture(kDx, kDy), &guess);
  EXPECT_EQ(SolvedLevelWidths(flow), (std::vector<int>{kSize_px / 4, kSize_px / 2, kSize_px}));
  EXPECT_LE(CompareFlow(UniformFlow(kDx, kDy), guided, InteriorMask()).mean_epe_px,
            kMaxTranslationEpe_px);
  const cv::Mat unguided = flow.Compute(Texture(0, 0), Texture(kDx, kDy));
  const std::vector<int> widths = SolvedLevelWidths(flow);
  EXPECT_GT(widths.size(), 3u);
  EXPECT_LT(widths.front(), kGuidedWidth_px);
  EXPECT_GE(widths.front(), kMinPyramidSide_px);
  EXPECT_LE(CompareFlow(UniformFlow(kDx, kDy), unguided, InteriorMask()).mean_epe_px,
            kMaxTranslationEpe_px);
}

/// ‖rhs − A·dw‖ / ‖rhs‖, recomputed independently of CG's recursion.
double TrueRelativeResidual(const ClgSystem& system, const cv::Mat& du, const cv::Mat& dv) {
  cv::Mat au, av, bu, bv;
  ApplyClgOperator(system, du, dv, au, av);
  ClgRightHandSide(system, bu, bv);
  const double r = std::sqrt(cv::norm(bu - au, cv::NORM_L2SQR) + cv::norm(bv - av, cv::NORM_L2SQR));
  const double b = std::sqrt(cv::norm(bu, cv::NORM_L2SQR) + cv::norm(bv, cv::NORM_L2SQR));
  return r / b;
}

/// No warp raises its level's energy, and each warp starts from the energy the last one left.
void ExpectEnergyNeverRises(const std::vector<WarpReport>& warps) {
  ASSERT_FALSE(warps.empty());
  for (std::size_t i = 0; i < warps.size(); ++i) {
    const WarpReport& w = warps[i];
    EXPECT_LE(w.energy_after, w.energy_before * (1.0 + kEnergyRelTol))
        << "level " << w.level << " warp " << w.warp;
    if (i > 0 && warps[i - 1].level == w.level) {
      EXPECT_NEAR(w.energy_before, warps[i - 1].energy_after, kEnergyRelTol * w.energy_before);
    }
  }
}

ClgSystem SystemAtZeroFlow(double dx, double dy, double alpha) {
  const cv::Mat i1 = Texture(0, 0) / 255.0, i2 = Texture(dx, dy) / 255.0;
  const cv::Mat zero = cv::Mat::zeros(i1.size(), CV_32FC1);
  const cv::Mat valid = cv::Mat::ones(i1.size(), CV_8UC1);
  return BuildClgSystem(i1, i2, valid, zero, zero, 1.0, alpha);
}

/// Both preconditioners must meet the same contract.
class ClgCg : public ::testing::TestWithParam<ClgPreconditioner> {};

TEST_P(ClgCg, ReachesStatedResidual) {
  const ClgSystem system = SystemAtZeroFlow(0.6, 0.3, LkHsFlowOptions{}.smoothness);
  cv::Mat du, dv;
  const CgResult cg =
      SolveClgIncrement(system, kCgTolerance, 5000, du, dv, false, nullptr, GetParam());
  EXPECT_LE(cg.relative_residual, kCgTolerance);
  EXPECT_GT(cg.iterations, 0);
  EXPECT_LE(TrueRelativeResidual(system, du, dv), kResidualSlack * kCgTolerance);
}

TEST_P(ClgCg, ModelEnergyDecreasesEveryIteration) {
  const ClgSystem system = SystemAtZeroFlow(0.6, 0.3, LkHsFlowOptions{}.smoothness);
  cv::Mat du, dv;
  const CgResult cg =
      SolveClgIncrement(system, kCgTolerance, 5000, du, dv, true, nullptr, GetParam());
  ASSERT_EQ(cg.model_energy.size(), static_cast<std::size_t>(cg.iterations) + 1);
  for (std::size_t i = 1; i < cg.model_energy.size(); ++i) {
    EXPECT_LE(cg.model_energy[i],
              cg.model_energy[i - 1] + kEnergyRelTol * std::abs(cg.model_energy[i - 1]))
        << "iteration " << i;
  }
  EXPECT_LT(cg.model_energy.back(), 0.0);
}

TEST(LkHsFlow, EnergyDoesNotIncreaseAcrossWarps) {
  LkHsFlowOptions options;
  options.warps_per_level = 4;
  LkHsFlow flow(options);
  flow.Compute(Texture(0, 0), Texture(2.3, -1.4));
  ExpectEnergyNeverRises(flow.last_report().warps);
}

TEST(LkHsFlow, RobustSmoothnessRecoversTranslationWithoutRaisingEnergy) {
  constexpr double kDx = 2.3, kDy = -1.4;
  LkHsFlowOptions options;
  options.smoothness_epsilon = 0.05;
  options.warps_per_level = 2;
  LkHsFlow flow(options);
  const cv::Mat result = flow.Compute(Texture(0, 0), Texture(kDx, kDy));
  EXPECT_LE(CompareFlow(UniformFlow(kDx, kDy), result, InteriorMask()).mean_epe_px,
            kMaxTranslationEpe_px);
  for (const WarpReport& w : flow.last_report().warps) {
    EXPECT_LE(w.energy_after, w.energy_before * (1.0 + kEnergyRelTol))
        << "level " << w.level << " warp " << w.warp;
  }
}

TEST_P(ClgCg, WeightedSmoothnessReachesStatedResidual) {
  const cv::Mat i1 = Texture(0, 0) / 255.0, i2 = Texture(0.6, 0.3) / 255.0;
  // A flow with a step, so the robust edge weights vary.
  cv::Mat u = cv::Mat::zeros(i1.size(), CV_32FC1), v = cv::Mat::zeros(i1.size(), CV_32FC1);
  u(cv::Rect(0, 0, kSize_px / 2, kSize_px)) = 1.0f;
  const cv::Mat valid = cv::Mat::ones(i1.size(), CV_8UC1);
  const ClgSystem system =
      BuildClgSystem(i1, i2, valid, u, v, 1.0, LkHsFlowOptions{}.smoothness, 0.05);
  ASSERT_FALSE(system.edge_right.empty());
  cv::Mat du, dv;
  const CgResult cg =
      SolveClgIncrement(system, kCgTolerance, 5000, du, dv, false, nullptr, GetParam());
  EXPECT_LE(cg.relative_residual, kCgTolerance);
  EXPECT_LE(TrueRelativeResidual(system, du, dv), kResidualSlack * kCgTolerance);
}

TEST_P(ClgCg, ImageWeightedSmoothnessReachesStatedResidual) {
  // A bright square on the texture: its outline gets the least image weight.
  cv::Mat i1 = Texture(0, 0) / 255.0, i2 = Texture(0.6, 0.3) / 255.0;
  i1(cv::Rect(32, 32, 64, 64)) += kStepContrast;
  i2(cv::Rect(32, 32, 64, 64)) += kStepContrast;
  const cv::Mat zero = cv::Mat::zeros(i1.size(), CV_32FC1);
  const cv::Mat valid = cv::Mat::ones(i1.size(), CV_8UC1);
  const EdgeWeights g = ImageEdgeWeights(i1, kEdgeContrast, kEdgeMinWeight);
  const ClgSystem system =
      BuildClgSystem(i1, i2, valid, zero, zero, 1.0, LkHsFlowOptions{}.smoothness, 0.0, g);
  ASSERT_FALSE(system.edge_right.empty());
  cv::Mat du, dv;
  const CgResult cg =
      SolveClgIncrement(system, kCgTolerance, 5000, du, dv, true, nullptr, GetParam());
  EXPECT_LE(cg.relative_residual, kCgTolerance);
  for (std::size_t i = 1; i < cg.model_energy.size(); ++i) {
    EXPECT_LE(cg.model_energy[i],
              cg.model_energy[i - 1] + kEnergyRelTol * std::abs(cg.model_energy[i - 1]))
        << "iteration " << i;
  }
  EXPECT_LE(TrueRelativeResidual(system, du, dv), kResidualSlack * kCgTolerance);
}

INSTANTIATE_TEST_SUITE_P(Preconditioners, ClgCg,
                         ::testing::Values(ClgPreconditioner::kBlockJacobi,
                                           ClgPreconditioner::kMultigrid));

TEST(ImageEdgeWeights, CutAcrossIntensityEdgesOnly) {
  cv::Mat image(16, 16, CV_32FC1, cv::Scalar(0.5));
  image(cv::Rect(8, 0, 8, 16)) += kStepContrast;  // a vertical edge between columns 7 and 8
  const EdgeWeights g = ImageEdgeWeights(image, kEdgeContrast, kEdgeMinWeight);
  ASSERT_EQ(g.right.size(), image.size());
  ASSERT_EQ(g.down.size(), image.size());
  for (int l = 0; l < 16; ++l) {
    for (int k = 0; k < 16; ++k) {
      const float right = g.right.at<float>(l, k), down = g.down.at<float>(l, k);
      if (k == 15) {
        EXPECT_EQ(right, 0.0f);
      } else if (k == 7) {
        // exp(−(0.2/0.04)²) = exp(−25) lies below the least weight.
        EXPECT_FLOAT_EQ(right, static_cast<float>(kEdgeMinWeight));
      } else {
        EXPECT_FLOAT_EQ(right, 1.0f);
      }
      EXPECT_FLOAT_EQ(down, l == 15 ? 0.0f : 1.0f);
    }
  }
  // One contrast away the weight is exp(−1).
  cv::Mat ramp(2, 2, CV_32FC1, cv::Scalar(0.0));
  ramp.at<float>(0, 1) = static_cast<float>(kEdgeContrast);
  EXPECT_NEAR(ImageEdgeWeights(ramp, kEdgeContrast, kEdgeMinWeight).right.at<float>(0, 0),
              std::exp(-1.0), 1e-6);
  EXPECT_TRUE(ImageEdgeWeights(image, 0.0, kEdgeMinWeight).empty());
}

TEST(LkHsFlow, ImageEdgeWeightsRecoverTranslationWithoutRaisingEnergy) {
  constexpr double kDx = 2.3, kDy = -1.4;
  LkHsFlowOptions options;
  options.image_edge_contrast = kEdgeContrast;
  options.warps_per_level = 2;
  LkHsFlow flow(options);
  const cv::Mat result = flow.Compute(Texture(0, 0), Texture(kDx, kDy));
  EXPECT_LE(CompareFlow(UniformFlow(kDx, kDy), result, InteriorMask()).mean_epe_px,
            kMaxTranslationEpe_px);
  ExpectEnergyNeverRises(flow.last_report().warps);
}

// The safeguard's energy is FlowEnergy with the image weights: on one level, with no
// pre-smoothing and no median, the reported energy is FlowEnergy of the returned flow.
TEST(LkHsFlow, ReportedEnergyIsFlowEnergyWithImageWeights) {
  LkHsFlowOptions options;
  options.pyramid_levels = 1;
  options.presmoothing_sigma_px = 0.0;
  options.image_edge_contrast = kEdgeContrast;
  options.smoothness_epsilon = 0.05;
  LkHsFlow flow(options);
  const cv::Mat i1 = Texture(0, 0), i2 = Texture(0.6, 0.3);
  const cv::Mat result = flow.Compute(i1, i2);
  ASSERT_EQ(flow.last_report().warps.size(), 1u);
  const cv::Mat u1 = i1 / 255.0, u2 = i2 / 255.0;
  const double e = FlowEnergy(u1, u2, result, options.smoothness, options.smoothness_epsilon,
                              ImageEdgeWeights(u1, kEdgeContrast, options.image_edge_min_weight));
  EXPECT_NEAR(flow.last_report().warps[0].energy_after, e, kEnergyRelTol * e);
  // Without the weights the energy differs: the test can tell them apart.
  EXPECT_GT(
      std::abs(FlowEnergy(u1, u2, result, options.smoothness, options.smoothness_epsilon) - e),
      kEnergyRelTol * e);
}

TEST(ClgCgMultigrid, NeedsFarFewerIterationsThanBlockJacobi) {
  const ClgSystem system = SystemAtZeroFlow(0.6, 0.3, LkHsFlowOptions{}.smoothness);
  cv::Mat du, dv;
  const CgResult jacobi = SolveClgIncrement(system, kCgTolerance, 5000, du, dv, false, nullptr,
                                            ClgPreconditioner::kBlockJacobi);
  const CgResult multigrid = SolveClgIncrement(system, kCgTolerance, 5000, du, dv, false, nullptr,
                                               ClgPreconditioner::kMultigrid);
  std::printf("CG iterations to %.0e: block Jacobi %d, multigrid %d\n", kCgTolerance,
              jacobi.iterations, multigrid.iterations);
  EXPECT_LE(multigrid.iterations * kMinMultigridIterationRatio, jacobi.iterations);
}

// The passes run on OpenCV's threads; the flow and the report must be the same bytes whatever
// their number (every dot product and energy is summed per row, then in row order).
TEST(LkHsFlow, SameBytesOnOneAndTwoThreads) {
  // The two finest levels take the parallel passes, the coarser ones the serial ones.
  constexpr int kLargeSize_px = 224;
  static_assert((kLargeSize_px / 2) * (kLargeSize_px / 2) >= kParallelMinPixels);
  const cv::Mat i1 = Texture(0, 0, 7, kLargeSize_px), i2 = Texture(1.7, -0.9, 7, kLargeSize_px);
  LkHsFlowOptions robust;
  robust.smoothness_epsilon = 0.05;
  robust.image_edge_contrast = kEdgeContrast;
  robust.warps_per_level = 2;
  robust.median_on_finest_level = true;
  LkHsFlowOptions jacobi;
  jacobi.cg_preconditioner = ClgPreconditioner::kBlockJacobi;
  for (const LkHsFlowOptions& options : {LkHsFlowOptions{}, robust, jacobi}) {
    cv::Mat flows[2];
    std::vector<WarpReport> reports[2];
    for (int i = 0; i < 2; ++i) {
      const ScopedThreads threads(i + 1);
      LkHsFlow flow(options);
      flows[i] = flow.Compute(i1, i2);
      reports[i] = flow.last_report().warps;
    }
    ASSERT_EQ(flows[0].size(), flows[1].size());
    ASSERT_EQ(flows[0].type(), flows[1].type());
    ASSERT_TRUE(flows[0].isContinuous() && flows[1].isContinuous());
    EXPECT_EQ(cv::norm(flows[0], flows[1], cv::NORM_INF), 0.0);
    EXPECT_EQ(std::memcmp(flows[0].data, flows[1].data, flows[0].total() * flows[0].elemSize()), 0);
    ASSERT_EQ(reports[0].size(), reports[1].size());
    for (std::size_t k = 0; k < reports[0].size(); ++k) {
      EXPECT_EQ(reports[0][k].cg_iterations, reports[1][k].cg_iterations);
      EXPECT_EQ(reports[0][k].cg_relative_residual, reports[1][k].cg_relative_residual);
      EXPECT_EQ(reports[0][k].energy_before, reports[1][k].energy_before);
      EXPECT_EQ(reports[0][k].energy_after, reports[1][k].energy_after);
    }
  }
}

TEST(LkHsFlowOptions, ValidatorNamesEveryBadField) {
  LkHsFlowOptions o;
  EXPECT_TRUE(o.Problems().empty());
  o.smoothness = -1.0;
  o.scale_factor = 1.5;
  o.median_filter_px = 4;
  o.smoothness_epsilon = -0.1;
  o.finest_level = -1;
  o.cg_max_iterations_finest = 0;
  o.image_edge_contrast = -0.01;
  o.image_edge_min_weight = 0.0;
  o.guided_min_level_width_px = -1;
  const std::string problems = o.Problems();
  EXPECT_NE(problems.find("guided_min_level_width_px"), std::string::npos);
  EXPECT_NE(problems.find("image_edge_contrast"), std::string::npos);
  EXPECT_NE(problems.find("image_edge_min_weight"), std::string::npos);
  EXPECT_NE(problems.find("smoothness"), std::string::npos);
  EXPECT_NE(problems.find("scale_factor"), std::string::npos);
  EXPECT_NE(problems.find("median_filter_px"), std::string::npos);
  EXPECT_NE(problems.find("smoothness_epsilon"), std::string::npos);
  EXPECT_NE(problems.find("finest_level"), std::string::npos);
  EXPECT_NE(problems.find("cg_max_iterations_finest"), std::string::npos);
  EXPECT_THROW(LkHsFlow{o}, std::invalid_argument);
}

TEST(FlowEstimator, RejectsBadInputsForEveryMethod) {
  const cv::Mat good = Texture(0, 0);
  const cv::Mat smaller = good(cv::Rect(0, 0, 64, 64)).clone();
  const cv::Mat tiny(1, 1, CV_8UC1, cv::Scalar(0));
  const cv::Mat colour(kSize_px, kSize_px, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat not_finite = good.clone();
  not_finite.at<float>(3, 3) = std::nanf("");
  const cv::Mat bad_guess = cv::Mat::zeros(8, 8, CV_32FC2);
  for (const char* method : {"fbn", "dis-fast", "dis-medium", "farneback"}) {
    const auto estimator = MakeFlowEstimator(method);
    EXPECT_THROW(estimator->Compute(good, smaller), std::invalid_argument) << method;
    EXPECT_THROW(estimator->Compute(tiny, tiny), std::invalid_argument) << method;
    EXPECT_THROW(estimator->Compute(colour, colour), std::invalid_argument) << method;
    EXPECT_THROW(estimator->Compute(good, not_finite), std::invalid_argument) << method;
    EXPECT_THROW(estimator->Compute(good, good, &bad_guess), std::invalid_argument) << method;
    EXPECT_EQ(estimator->Compute(good, good).type(), CV_32FC2) << method;
  }
  EXPECT_THROW(MakeFlowEstimator("sift"), std::invalid_argument);
}

TEST(CompareFlow, SkipsUnknownAndMeasuresKnownError) {
  cv::Mat gt = UniformFlow(1.0, 0.0), f = UniformFlow(1.0, 0.5);
  gt.at<cv::Vec2f>(0, 0) = cv::Vec2f(std::nanf(""), std::nanf(""));
  const FlowError e = CompareFlow(gt, f);
  EXPECT_EQ(e.pixel_count, kSize_px * kSize_px - 1);
  EXPECT_NEAR(e.mean_epe_px, 0.5, 1e-6);
  EXPECT_NEAR(e.median_epe_px, 0.5, 1e-6);
}

}  // namespace
}  // namespace fbn::nav
