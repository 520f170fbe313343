// The seeded procedural textures: determinism, seeds, albedo range, periodicity, band limit.

#include "sim/floor_texture.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace fbn::sim {
namespace {

constexpr double kAlbedoRangeTol = 1.0 / 255.0 + 1e-9;  // one grey level
constexpr double kMinCarpetStdGrey = 10.0;              // enough texture for flow
constexpr double kMaxNyquistEnergyShare = 0.01;         // band-limited: little 2-texel energy
constexpr double kMaxWrapStepGrey = 12.0;               // periodic patterns wrap smoothly

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         std::equal(a.datastart, a.dataend, b.datastart, b.dataend);
}

FloorTextureMap Make(FloorTexture texture, std::uint64_t seed) {
  FloorSpec spec;
  spec.texture = texture;
  spec.seed = seed;
  return MakeFloorTexture(spec, -1.0, -0.75, 2.0, 1.5);
}

class FloorTextures : public ::testing::TestWithParam<FloorTexture> {};

TEST_P(FloorTextures, SameSeedSameBytesOtherSeedOtherBytes) {
  const FloorTextureMap a = Make(GetParam(), 3);
  const FloorTextureMap b = Make(GetParam(), 3);
  const FloorTextureMap c = Make(GetParam(), 4);
  ASSERT_EQ(a.albedo.type(), CV_8UC1);
  EXPECT_EQ(a.albedo.cols, 2.0 * kDefaultFloorTexelsPerMetre);
  EXPECT_EQ(a.albedo.rows, 1.5 * kDefaultFloorTexelsPerMetre);
  EXPECT_TRUE(Identical(a.albedo, b.albedo));
  EXPECT_FALSE(Identical(a.albedo, c.albedo));
  EXPECT_GT(cv::norm(a.albedo, c.albedo, cv::NORM_L1) / a.albedo.total(), 5.0);
}

TEST_P(FloorTextures, AlbedoSpansMeanPlusMinusHalfTheContrast) {
  const FloorSpec spec;
  const FloorTextureMap map = Make(GetParam(), 9);
  double lo = 0.0;
  double hi = 0.0;
  cv::minMaxLoc(map.albedo, &lo, &hi);
  EXPECT_GE(lo / 255.0, spec.mean_intensity - 0.5 * spec.contrast - kAlbedoRangeTol);
  EXPECT_LE(hi / 255.0, spec.mean_intensity + 0.5 * spec.contrast + kAlbedoRangeTol);
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(map.albedo, mean, stddev);
  EXPECT_NEAR(mean[0] / 255.0, spec.mean_intensity, 0.1 * spec.contrast);
  EXPECT_GT(stddev[0], kMinCarpetStdGrey);
}

TEST_P(FloorTextures, IsBandLimited) {
  // Energy of the 2×2 checkerboard component (the texel Nyquist frequency) relative to the
  // texture's variance: the high-pass response of [1 −1; −1 1]/4.
  const FloorTextureMap map = Make(GetParam(), 5);
  cv::Mat albedo;
  map.albedo.convertTo(albedo, CV_64F);
  const cv::Mat kernel = (cv::Mat_<double>(2, 2) << 0.25, -0.25, -0.25, 0.25);
  cv::Mat nyquist;
  cv::filter2D(albedo, nyquist, CV_64F, kernel);
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(albedo, mean, stddev);
  const double share = cv::mean(nyquist.mul(nyquist))[0] / (stddev[0] * stddev[0]);
  EXPECT_LE(share, kMaxNyquistEnergyShare);
}

INSTANTIATE_TEST_SUITE_P(Kinds, FloorTextures,
                         ::testing::Values(FloorTexture::kCarpet, FloorTexture::kTile));

TEST(FloorTexture, RejectsNonPositiveSizes) {
  EXPECT_THROW(MakeFloorTexture(FloorSpec{}, 0.0, 0.0, 0.0, 1.0), std::invalid_argument);
}

TEST(ObstaclePattern, SeedsDeriveFromSceneSeedAndIdUnlessGiven) {
  ObstacleSpec a;
  a.id = 1;
  ObstacleSpec b = a;
  b.id = 2;
  EXPECT_NE(ObstaclePatternSeed(a, 1), ObstaclePatternSeed(b, 1));
  EXPECT_NE(ObstaclePatternSeed(a, 1), ObstaclePatternSeed(a, 2));
  a.pattern_seed = 77;
  EXPECT_EQ(ObstaclePatternSeed(a, 1), 77u);
}

TEST(ObstaclePattern, PatternsAreDeterministicPeriodicAndAroundTheIntensity) {
  for (SurfacePattern pattern :
       {SurfacePattern::kUniform, SurfacePattern::kChecker, SurfacePattern::kNoise}) {
    ObstacleSpec o;
    o.pattern = pattern;
    o.intensity = 0.6;
    const SurfacePatternMap a = MakeObstaclePattern(o, 8);
    const SurfacePatternMap b = MakeObstaclePattern(o, 8);
    EXPECT_TRUE(Identical(a.albedo, b.albedo));
    EXPECT_GT(a.period_m, 0.0);
    cv::Scalar mean = cv::mean(a.albedo);
    EXPECT_LE(mean[0] / 255.0, o.intensity + kAlbedoRangeTol);
    // Periodic: the step from the last column to the first is like any other step.
    double max_wrap_step = 0.0;
    for (int j = 0; j < a.albedo.rows; ++j) {
      max_wrap_step =
          std::max(max_wrap_step, std::abs(a.albedo.at<std::uint8_t>(j, 0) -
                                           a.albedo.at<std::uint8_t>(j, a.albedo.cols - 1) + 0.0));
    }
    if (pattern != SurfacePattern::kChecker) {
      EXPECT_LE(max_wrap_step, kMaxWrapStepGrey);
    }
    if (pattern == SurfacePattern::kUniform) {
      double lo = 0.0;
      double hi = 0.0;
      cv::minMaxLoc(a.albedo, &lo, &hi);
      EXPECT_EQ(lo, hi);
    }
    if (pattern == SurfacePattern::kNoise) {
      EXPECT_FALSE(Identical(a.albedo, MakeObstaclePattern(o, 9).albedo));
    }
  }
}

}  // namespace
}  // namespace fbn::sim
