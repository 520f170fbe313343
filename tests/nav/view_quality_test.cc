// The view-quality measure against images whose noise and texture are known by construction.
#include "nav/view_quality.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace fbn::nav {
namespace {

/// Immerkær's estimate on Gaussian noise over smooth content: within this fraction of σ.
constexpr double kNoiseTolerance = 0.15;
/// A textured floor (blobs, spread about 50 grey) under σ = 2 noise: at least this ratio.
constexpr double kTexturedRatio = 20.0;
/// Noise alone (a uniform grey): the ratio stays within this of 1 (the contract's calibration).
constexpr double kNoiseOnlyTolerance = 0.15;
/// A dim floor, blobs of spread 1 grey under σ = 2 noise: the ratio stays under this.
constexpr double kDimRatio = 3.0;

cv::Mat WithNoise(cv::Mat image, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  cv::Mat out(image.size(), CV_8UC1);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      out.at<std::uint8_t>(y, x) =
          cv::saturate_cast<std::uint8_t>(image.at<float>(y, x) + noise(rng));
    }
  }
  return out;
}

/// A ramp (planar intensity, which the noise mask cancels) from 60 to 180 grey.
cv::Mat Ramp() {
  cv::Mat ramp(240, 320, CV_32F);
  for (int y = 0; y < ramp.rows; ++y) {
    for (int x = 0; x < ramp.cols; ++x) ramp.at<float>(y, x) = 60.0f + 0.25f * x + 0.2f * y;
  }
  return ramp;
}

/// Blobs a few pixels across, grey spread about `spread` round `mean`.
cv::Mat Blobs(double mean, double spread, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  cv::Mat white(240, 320, CV_32F);
  for (int y = 0; y < white.rows; ++y) {
    for (int x = 0; x < white.cols; ++x) white.at<float>(y, x) = g(rng);
  }
  cv::Mat blobs;
  cv::GaussianBlur(white, blobs, {0, 0}, 1.5);
  cv::Scalar m, s;
  cv::meanStdDev(blobs, m, s);
  return (blobs - m[0]) * (spread / s[0]) + mean;
}

TEST(ViewQuality, NoiseOfARampIsTheAddedSigma) {
  for (const double sigma : {1.0, 2.0, 5.0}) {
    const double estimate = NoiseSigmaGrey(WithNoise(Ramp(), sigma, 3));
    EXPECT_NEAR(estimate, sigma, kNoiseTolerance * sigma) << "sigma " << sigma;
  }
}

TEST(ViewQuality, ATexturedFloorStandsWellAboveItsNoise) {
  const ViewQuality q = MeasureViewQuality(WithNoise(Blobs(128, 50, 5), 2.0, 9));
  std::printf("textured: noise %.2f, texture %.2f, ratio %.1f\n", q.noise_grey, q.texture_grey,
              q.contrast_ratio);
  EXPECT_GE(q.contrast_ratio, kTexturedRatio);
}

TEST(ViewQuality, NoiseAloneAndADimFloorStayNearOne) {
  const ViewQuality flat = MeasureViewQuality(WithNoise(cv::Mat(240, 320, CV_32F, 32.0f), 2.0, 4));
  const ViewQuality dim = MeasureViewQuality(WithNoise(Blobs(32, 1.0, 6), 2.0, 8));
  std::printf("noise only: ratio %.2f; dim: ratio %.2f\n", flat.contrast_ratio, dim.contrast_ratio);
  EXPECT_NEAR(flat.contrast_ratio, 1.0, kNoiseOnlyTolerance);
  EXPECT_LT(dim.contrast_ratio, kDimRatio);
}

TEST(ViewQuality, RefusesWhatItCannotMeasure) {
  EXPECT_THROW(NoiseSigmaGrey(cv::Mat(10, 10, CV_32F)), std::invalid_argument);
  EXPECT_DOUBLE_EQ(NoiseSigmaGrey(cv::Mat(2, 2, CV_8UC1, cv::Scalar(0))), 0.0);
  ViewQualityOptions even;
  even.detail_box_px = 4;
  EXPECT_THROW(MeasureViewQuality(cv::Mat(10, 10, CV_8UC1), even), std::invalid_argument);
}

}  // namespace
}  // namespace fbn::nav
