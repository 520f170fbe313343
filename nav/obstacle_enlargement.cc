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
  for (const Eigen::Vector3d& d_C : MoveDirections_C(floor, options)) {
    // The map shifted by r·d on the floor is the warp with the floor flow of s = −r·d.
    const Eigen::Isometry3d X_C2C1(Eigen::Translation3d(-robot_radius_m * d_C));
    const cv::Mat U = FloorPriorFlow(camera, floor, X_C2C1, options.max_floor_depth_m);
    for (int l = 0; l < h; ++l) {
      const cv::Vec2f* u = U.ptr<cv::Vec2f>(l);
      float* out = swept.ptr<float>(l);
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
