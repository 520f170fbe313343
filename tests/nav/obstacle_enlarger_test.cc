// ObstacleEnlarger against the sampling it tabulates: the enlargement as it was computed before
// the runs (every sample of every sweep, per call, kept here verbatim as the reference) must give
// the same map, bit for bit, on random maps, for cameras with and without roll, every option
// that changes the sweeps, repeated calls on one object and any thread count.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "nav/calibration.h"
#include "nav/floor_plane.h"
#include "nav/flow_prior.h"
#include "nav/obstacle_enlargement.h"
#include "obstacle_test_scene.h"

namespace fbn::nav {
namespace {

/// The sweep of a row whose flow stays in it, by a sparse table of maxima (NaN as −∞): the
/// samples of the 1 px sweep from k to k + u are every pixel between k and ⌊k + ½ + u⌋, so each
/// pixel's maximum is one O(1) range query instead of |u| samples.
void SweepAlongRow(const float* row, const cv::Vec2f* u, int width,
                   std::vector<std::vector<float>>& table, float* out) {
  constexpr float kMinusInf = -std::numeric_limits<float>::infinity();
  table.resize(1);
  table[0].assign(row, row + width);
  for (float& v : table[0]) {
    if (std::isnan(v)) v = kMinusInf;
  }
  for (int span = 1; 2 * span <= width; span *= 2) {
    const std::vector<float>& previous = table.back();
    std::vector<float> next(width - 2 * span + 1);
    for (std::size_t k = 0; k < next.size(); ++k) {
      next[k] = std::max(previous[k], previous[k + span]);
    }
    table.push_back(std::move(next));
  }
  for (int k = 0; k < width; ++k) {
    if (!std::isfinite(u[k][0]) || !std::isfinite(u[k][1]) || u[k][0] == 0.0f) continue;
    const int end = static_cast<int>(std::floor(k + 0.5 + u[k][0]));
    const int a = std::max(0, std::min(k, end)), b = std::min(width - 1, std::max(k, end));
    int level = 0;
    while ((2 << level) <= b - a + 1) ++level;
    const float best = std::max(table[level][a], table[level][b - (1 << level) + 1]);
    out[k] = std::max(out[k], best);
  }
}

/// The enlargement sampled per call (the implementation before ObstacleEnlarger).
cv::Mat ReferenceEnlarge(const cv::Mat& obstacle_map, const PinholeCamera& camera,
                         const FloorPlane& floor, double robot_radius_m,
                         const EnlargementOptions& options) {
  const int w = obstacle_map.cols, h = obstacle_map.rows;
  // The largest known value each pixel sees along any swept move (NaN samples skipped).
  cv::Mat swept(h, w, CV_32FC1, cv::Scalar(-std::numeric_limits<float>::infinity()));
  std::vector<std::vector<float>> table;
  for (const Eigen::Vector3d& d_C : EnlargementMoveDirections_C(floor, options)) {
    // The map shifted by r·d on the floor is the warp with the floor flow of s = −r·d.
    const Eigen::Isometry3d X_C2C1(Eigen::Translation3d(-robot_radius_m * d_C));
    const cv::Mat U = FloorPriorFlow(camera, floor, X_C2C1, options.max_floor_depth_m);
    for (int l = 0; l < h; ++l) {
      const cv::Vec2f* u = U.ptr<cv::Vec2f>(l);
      float* out = swept.ptr<float>(l);
      if (options.sweep_step_px <= 1.0 && FlowStaysInRow(u, w)) {
        SweepAlongRow(obstacle_map.ptr<float>(l), u, w, table, out);
        continue;
      }
      for (int k = 0; k < w; ++k) {
        const double length_px = std::hypot(u[k][0], u[k][1]);
        if (!std::isfinite(length_px)) continue;
        const int samples = static_cast<int>(std::ceil(length_px / options.sweep_step_px));
        if (samples == 0) continue;
        // Nearest pixel of (k, l) + λ·U, λ = i/samples: the +½ makes the truncation a rounding.
        const double dk = u[k][0] / samples, dl = u[k][1] / samples;
        double kk = k + 0.5, ll = l + 0.5;
        float best = out[k];
        for (int i = 1; i <= samples; ++i) {
          kk += dk;
          ll += dl;
          if (kk < 0.0 || ll < 0.0 || kk >= w || ll >= h) break;  // the segment left the image
          const float v = obstacle_map.ptr<float>(static_cast<int>(ll))[static_cast<int>(kk)];
          if (v > best) best = v;  // false for NaN
        }
        out[k] = best;
      }
    }
  }
  cv::Mat enlarged(h, w, CV_32FC1);
  for (int l = 0; l < h; ++l) {
    const float* in = obstacle_map.ptr<float>(l);
    const float* s = swept.ptr<float>(l);
    float* out = enlarged.ptr<float>(l);
    for (int k = 0; k < w; ++k) {
      if (std::isnan(in[k])) {
        out[k] = s[k] >= options.obstacle_threshold ? s[k] : in[k];
      } else {
        out[k] = std::max(in[k], s[k]);
      }
    }
  }
  return enlarged;
}

constexpr double kRadius_m = 0.23;
constexpr std::uint64_t kSeed = 42;
/// Fractions of a random map's pixels that are unknown, exactly free and exactly obstacle.
constexpr double kUnknownFraction = 0.2, kFreeFraction = 0.3, kObstacleFraction = 0.1;

/// Random obstacle-likeness in [0, 1]: NaN, 0 and 1 in the fractions above, uniform otherwise;
/// a few unknown blocks like the textureless faces of real maps.
cv::Mat RandomMap(const PinholeCamera& camera, std::mt19937_64& rng) {
  std::uniform_real_distribution<float> value(0.0f, 1.0f);
  std::uniform_real_distribution<double> kind(0.0, 1.0);
  cv::Mat map(camera.height_px(), camera.width_px(), CV_32FC1);
  for (int l = 0; l < map.rows; ++l) {
    for (int k = 0; k < map.cols; ++k) {
      const double c = kind(rng);
      map.at<float>(l, k) = c < kUnknownFraction ? std::numeric_limits<float>::quiet_NaN()
                            : c < kUnknownFraction + kFreeFraction                     ? 0.0f
                            : c < kUnknownFraction + kFreeFraction + kObstacleFraction ? 1.0f
                                                                                       : value(rng);
    }
  }
  std::uniform_int_distribution<int> x(0, map.cols - 20), y(0, map.rows - 20);
  for (int b = 0; b < 4; ++b) {
    map(cv::Rect(x(rng), y(rng), 20, 20)).setTo(std::numeric_limits<float>::quiet_NaN());
  }
  return map;
}

bool SameBytes(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int l = 0; l < a.rows; ++l) {
    if (std::memcmp(a.ptr(l), b.ptr(l), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

struct Case {
  const char* name;
  double roll_rad;
  EnlargementOptions options;
};

TEST(ObstacleEnlargerTest, SameBytesAsSamplingEverySweep) {
  const PinholeCamera camera = PinholeCamera::Wat902a();
  const std::vector<Case> cases = {
      {"defaults", 0.0, {}},
      {"nine moves (the navigator's)", 0.0, {.half_disc_moves = 9}},
      {"nine moves, six-byte runs (larger cameras)",
       0.0,
       {.half_disc_moves = 9, .pack_runs = false}},
      {"nine moves, rolled 0.1 rad", 0.1, {.half_disc_moves = 9}},
      {"the paper's three, far side, rolled -0.05 rad",
       -0.05,
       {.half_disc_moves = 3, .grow_far_side = true}},
      {"2.5 px steps (gaps between samples)", 0.0, {.sweep_step_px = 2.5}},
      {"0.5 px steps, rolled 0.1 rad", 0.1, {.sweep_step_px = 0.5}},
  };
  std::mt19937_64 rng(kSeed);
  for (const Case& c : cases) {
    Eigen::Isometry3d X_WC = test::CameraPose();
    X_WC.linear() =
        X_WC.linear() * Eigen::AngleAxisd(c.roll_rad, Eigen::Vector3d::UnitZ()).matrix();
    const FloorPlane floor = FloorPlane::FromCameraPose(X_WC);
    ObstacleEnlarger enlarger(camera, floor, kRadius_m, c.options);
    for (int trial = 0; trial < 2; ++trial) {
      const cv::Mat map = RandomMap(camera, rng);
      EXPECT_TRUE(SameBytes(enlarger.Enlarge(map),
                            ReferenceEnlarge(map, camera, floor, kRadius_m, c.options)))
          << c.name << ", map " << trial;
    }
  }
}

TEST(ObstacleEnlargerTest, AnyThreadCountGivesTheSameBytes) {
  const PinholeCamera camera = PinholeCamera::Wat902a();
  const FloorPlane floor = FloorPlane::FromCameraPose(test::CameraPose());
  ObstacleEnlarger enlarger(camera, floor, kRadius_m, {.half_disc_moves = 9});
  std::mt19937_64 rng(kSeed);
  const cv::Mat map = RandomMap(camera, rng);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const cv::Mat one = enlarger.Enlarge(map);
  cv::setNumThreads(2);
  const cv::Mat two = enlarger.Enlarge(map);
  cv::setNumThreads(threads);
  EXPECT_TRUE(SameBytes(one, two));
}

TEST(ObstacleEnlargerTest, FewerRunsThanSamples) {
  // The point of the tables: the navigator's nine moves answer ~6 M runs, not ~23 M samples.
  const PinholeCamera camera = PinholeCamera::Wat902a();
  const FloorPlane floor = FloorPlane::FromCameraPose(test::CameraPose());
  const ObstacleEnlarger enlarger(camera, floor, kRadius_m, {.half_disc_moves = 9});
  EXPECT_GT(enlarger.runs(), 0u);
  std::size_t samples = 0;
  for (const Eigen::Vector3d& d_C : EnlargementMoveDirections_C(floor, {.half_disc_moves = 9})) {
    const cv::Mat U =
        FloorPriorFlow(camera, floor, Eigen::Isometry3d(Eigen::Translation3d(-kRadius_m * d_C)));
    for (auto it = U.begin<cv::Vec2f>(); it != U.end<cv::Vec2f>(); ++it) {
      const double length_px = std::hypot((*it)[0], (*it)[1]);
      if (std::isfinite(length_px)) samples += static_cast<std::size_t>(std::ceil(length_px));
    }
  }
  std::printf("%zu runs for %zu samples\n", enlarger.runs(), samples);
  EXPECT_LT(2 * enlarger.runs(), samples);
}

TEST(ObstacleEnlargerTest, BadInputIsRefused) {
  const PinholeCamera camera = PinholeCamera::Wat902a();
  const FloorPlane floor = FloorPlane::FromCameraPose(test::CameraPose());
  EXPECT_THROW(ObstacleEnlarger(camera, floor, 0.0), std::invalid_argument);
  EXPECT_THROW(ObstacleEnlarger(camera, floor, kRadius_m, {.half_disc_moves = 2}),
               std::invalid_argument);
  ObstacleEnlarger enlarger(camera, floor, kRadius_m);
  EXPECT_THROW(enlarger.Enlarge(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(enlarger.Enlarge(cv::Mat(10, 10, CV_32FC1, cv::Scalar(0.0f))),
               std::invalid_argument);
}

}  // namespace
}  // namespace fbn::nav
