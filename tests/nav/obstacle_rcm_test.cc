// The RCM (section 2.5): obstacle-likeness to conductivity in (0, 1] by a histogram-chosen
// transfer function. Obstacles insulate, floor conducts, the boundary follows the histogram
// within its bounds, unknown conducts as configured, bad input is refused.
#include "nav/rcm.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "nav/planner.h"

namespace fbn::nav {
namespace {

constexpr int kWidth_px = 160;
constexpr int kHeight_px = 120;
/// "≈ 1 on free floor, ≈ 0 on obstacles" (section 2.5), for populations 0.2 from the boundary.
constexpr double kMinFreeConductivity = 0.999;
constexpr double kMaxObstacleConductivity = 1e-3;

/// Floor likeness uniform in [floor_lo, floor_hi], a block of obstacle likeness in [obs_lo, 1]
/// on the upper third, a seeded RNG.
cv::Mat BimodalMap(double floor_lo, double floor_hi, double obs_lo, std::uint64_t seed = 42) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> floor(static_cast<float>(floor_lo),
                                              static_cast<float>(floor_hi));
  std::uniform_real_distribution<float> obstacle(static_cast<float>(obs_lo), 1.0f);
  cv::Mat map(kHeight_px, kWidth_px, CV_32FC1);
  for (int l = 0; l < map.rows; ++l) {
    for (int k = 0; k < map.cols; ++k) {
      map.at<float>(l, k) = l < kHeight_px / 3 ? obstacle(rng) : floor(rng);
    }
  }
  return map;
}

TEST(Rcm, ObstaclesInsulateFloorConducts) {
  const cv::Mat map = BimodalMap(0.0, 0.1, 0.9);
  const cv::Mat rcm = RelativeConductivityMap(map);
  ASSERT_EQ(rcm.type(), CV_64FC1);
  ASSERT_EQ(rcm.size(), map.size());
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(rcm, &lo, &hi);
  EXPECT_GT(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  for (int l = 0; l < map.rows; ++l) {
    for (int k = 0; k < map.cols; ++k) {
      const double rho = rcm.at<double>(l, k);
      if (l < kHeight_px / 3) {
        EXPECT_LE(rho, kMaxObstacleConductivity) << k << "," << l;
      } else {
        EXPECT_GE(rho, kMinFreeConductivity) << k << "," << l;
      }
    }
  }
}

TEST(Rcm, BlockedExactlyAboveTheThreshold) {
  // A ramp of every likeness: ρ < kBlockedConductivity ⇔ o > τ.
  cv::Mat map(kHeight_px, kWidth_px, CV_32FC1);
  for (int l = 0; l < map.rows; ++l) {
    for (int k = 0; k < map.cols; ++k) {
      map.at<float>(l, k) = static_cast<float>(l * kWidth_px + k) / (kWidth_px * kHeight_px - 1);
    }
  }
  const double tau = RcmThreshold(map);
  const RcmOptions defaults;
  EXPECT_GE(tau, defaults.min_threshold);
  EXPECT_LE(tau, defaults.max_threshold);
  const cv::Mat rcm = RelativeConductivityMap(map);
  for (int l = 0; l < map.rows; ++l) {
    for (int k = 0; k < map.cols; ++k) {
      const double o = map.at<float>(l, k);
      EXPECT_EQ(rcm.at<double>(l, k) < kBlockedConductivity, o > tau) << o << " vs " << tau;
    }
  }
}

TEST(Rcm, TheThresholdFollowsTheHistogramWithinItsBounds) {
  // Floor lifted into [0.3, 0.5] (as depth noise lifts it) and obstacles above 0.9: Otsu's
  // split lies between the populations, so all the floor conducts, although it lies above the
  // lower bound 0.3, where a fixed boundary would block it.
  const cv::Mat raised = BimodalMap(0.3, 0.5, 0.9);
  const double tau = RcmThreshold(raised);
  EXPECT_GT(tau, 0.5);
  EXPECT_LT(tau, 0.9);
  const cv::Mat rcm = RelativeConductivityMap(raised);
  EXPECT_EQ(cv::countNonZero(rcm(cv::Rect(0, kHeight_px / 3, kWidth_px,
                                          kHeight_px - kHeight_px / 3)) < kBlockedConductivity),
            0);
  // Only floor: no second population; the boundary stays at its lower bound, nothing blocks.
  const cv::Mat floor_only = BimodalMap(
      0.0, 0.2, 0.0)(cv::Rect(0, kHeight_px / 3, kWidth_px, kHeight_px - kHeight_px / 3));
  EXPECT_DOUBLE_EQ(RcmThreshold(floor_only.clone()), RcmOptions{}.min_threshold);
  EXPECT_EQ(cv::countNonZero(RelativeConductivityMap(floor_only.clone()) < kBlockedConductivity),
            0);
  // Only obstacles: the boundary stays at its upper bound, everything blocks.
  const cv::Mat obstacles_only =
      BimodalMap(0.0, 0.2, 0.8)(cv::Rect(0, 0, kWidth_px, kHeight_px / 3));
  EXPECT_DOUBLE_EQ(RcmThreshold(obstacles_only.clone()), RcmOptions{}.max_threshold);
  EXPECT_EQ(
      cv::countNonZero(RelativeConductivityMap(obstacles_only.clone()) >= kBlockedConductivity), 0);
}

TEST(Rcm, UnknownConductsAsConfigured) {
  cv::Mat map = BimodalMap(0.0, 0.1, 0.9);
  const cv::Rect hole(10, 60, 20, 20);
  map(hole).setTo(std::numeric_limits<float>::quiet_NaN());
  const cv::Mat rcm = RelativeConductivityMap(map);
  for (int l = hole.y; l < hole.br().y; ++l) {
    for (int k = hole.x; k < hole.br().x; ++k) {
      EXPECT_EQ(rcm.at<double>(l, k), RcmOptions{}.unknown_conductivity);
    }
  }
  EXPECT_GE(RcmOptions{}.unknown_conductivity, kBlockedConductivity) << "the documented default";
  RcmOptions insulating;
  insulating.unknown_conductivity = 0.1;
  EXPECT_EQ(RelativeConductivityMap(map, insulating).at<double>(hole.y, hole.x), 0.1);
  // All unknown: nothing to build a histogram from; the bounds decide.
  const cv::Mat all_unknown(kHeight_px, kWidth_px, CV_32FC1,
                            cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_DOUBLE_EQ(RcmThreshold(all_unknown), RcmOptions{}.min_threshold);
}

TEST(Rcm, BadInputIsRefused) {
  EXPECT_THROW(RelativeConductivityMap(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(RelativeConductivityMap(cv::Mat(4, 4, CV_64FC1, cv::Scalar(0.0))),
               std::invalid_argument);
  EXPECT_THROW(RcmThreshold(cv::Mat(4, 4, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  RcmOptions o;
  o.min_threshold = 0.8;
  o.max_threshold = 0.6;
  o.histogram_bins = 1;
  o.transition_width = 0.0;
  o.min_conductivity = 0.0;
  o.unknown_conductivity = 1.5;
  const std::string problems = o.Problems();
  for (const char* name : {"threshold", "histogram_bins", "transition_width", "min_conductivity",
                           "unknown_conductivity"}) {
    EXPECT_NE(problems.find(name), std::string::npos) << name << " in:\n" << problems;
  }
  EXPECT_THROW(RelativeConductivityMap(BimodalMap(0.0, 0.1, 0.9), o), std::invalid_argument);
  EXPECT_TRUE(RcmOptions{}.Problems().empty());
}

}  // namespace
}  // namespace fbn::nav
