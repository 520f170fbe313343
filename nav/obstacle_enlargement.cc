#include "nav/obstacle_enlargement.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>

#include "nav/flow_prior.h"

namespace fbn::nav {
namespace {

/// Below this length of the optical axis projected on the floor there is no forward direction.
constexpr double kMinForwardNorm = 1e-6;

/// The floor directions of the moves, in C, unit length.
std::vector<Eigen::Vector3d> MoveDirections_C(const FloorPlane& floor,
                                              const EnlargementOptions& options) {
  const Eigen::Vector3d& N = floor.normal_C();
  const Eigen::Vector3d axis_C = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d forward_C = axis_C - axis_C.dot(N) * N;
  if (forward_C.norm() < kMinForwardNorm) {
    throw std::invalid_argument(
        "EnlargeObstacles: the optical axis is normal to the floor, no forward direction");
  }
  forward_C.normalize();
  const Eigen::Vector3d left_C = N.cross(forward_C);
  std::vector<Eigen::Vector3d> directions;
  const int n = options.half_disc_moves;
  for (int j = 0; j < n; ++j) {
    const double phi = std::numbers::pi * j / (n - 1);
    directions.push_back(std::cos(phi) * left_C - std::sin(phi) * forward_C);
    if (options.grow_far_side && j > 0 && j < n - 1) {
      directions.push_back(std::cos(phi) * left_C + std::sin(phi) * forward_C);
    }
  }
  return directions;
}

/// Rows whose floor flow moves less than this vertically keep every sample of the sweep in the row.
constexpr double kMaxInRowDrift_px = 0.49;

/// Whether every finite flow vector of a row stays within its row (|v| < kMaxInRowDrift_px): the
/// lateral moves of a camera without roll.
bool StaysInRow(const cv::Vec2f* u, int width) {
  for (int k = 0; k < width; ++k) {
    if (std::isfinite(u[k][0]) && std::isfinite(u[k][1]) &&
        !(std::abs(u[k][1]) < kMaxInRowDrift_px)) {
      return false;
    }
  }
  return true;
}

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

}  // namespace

std::string EnlargementOptions::Problems() const {
  std::ostringstream out;
  if (half_disc_moves < 3) out << "half_disc_moves must be >= 3, is " << half_disc_moves << "\n";
  if (!std::isfinite(sweep_step_px) || !(sweep_step_px > 0.0)) {
    out << "sweep_step_px must be finite and > 0, is " << sweep_step_px << "\n";
  }
  if (!std::isfinite(obstacle_threshold)) {
    out << "obstacle_threshold must be finite, is " << obstacle_threshold << "\n";
  }
  if (!(max_floor_depth_m > 0.0)) {
    out << "max_floor_depth_m must be > 0, is " << max_floor_depth_m << "\n";
  }
  return out.str();
}

void EnlargementOptions::Validate() const {
  const std::string problems = Problems();
  if (!problems.empty()) throw std::invalid_argument("bad EnlargementOptions:\n" + problems);
}

cv::Mat EnlargeObstacles(const cv::Mat& obstacle_map, const PinholeCamera& camera,
                         const FloorPlane& floor, double robot_radius_m,
                         const EnlargementOptions& options) {
  options.Validate();
  if (obstacle_map.empty() || obstacle_map.type() != CV_32FC1) {
    throw std::invalid_argument("EnlargeObstacles: the map must be a non-empty CV_32FC1 image");
  }
  if (obstacle_map.cols != camera.width_px() || obstacle_map.rows != camera.height_px()) {
    throw std::invalid_argument(
        "EnlargeObstacles: the map is " + std::to_string(obstacle_map.cols) + "x" +
        std::to_string(obstacle_map.rows) + ", the camera " + std::to_string(camera.width_px()) +
        "x" + std::to_string(camera.height_px()));
  }
  if (!std::isfinite(robot_radius_m) || !(robot_radius_m > 0.0)) {
    throw std::invalid_argument("EnlargeObstacles: robot_radius_m must be finite and > 0, is " +
                                std::to_string(robot_radius_m));
  }
  const int w = obstacle_map.cols, h = obstacle_map.rows;
  // The largest known value each pixel sees along any swept move (NaN samples skipped).
  cv::Mat swept(h, w, CV_32FC1, cv::Scalar(-std::numeric_limits<float>::infinity()));
  std::vector<std::vector<float>> table;
  for (const Eigen::Vector3d& d_C : MoveDirections_C(floor, options)) {
    // The map shifted by r·d on the floor is the warp with the floor flow of s = −r·d.
    const Eigen::Isometry3d X_C2C1(Eigen::Translation3d(-robot_radius_m * d_C));
    const cv::Mat U = FloorPriorFlow(camera, floor, X_C2C1, options.max_floor_depth_m);
    for (int l = 0; l < h; ++l) {
      const cv::Vec2f* u = U.ptr<cv::Vec2f>(l);
      float* out = swept.ptr<float>(l);
      if (options.sweep_step_px <= 1.0 && StaysInRow(u, w)) {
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

}  // namespace fbn::nav
