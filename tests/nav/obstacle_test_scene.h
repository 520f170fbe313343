#pragma once
/// @file
/// Closed-form scenes for the obstacle-stage unit tests: the floor z = 0 of W and axis-aligned
/// boxes on it, seen by the WAT-902A at the B12's mount (0.5 m high, 30° down, looking along +x
/// of W). Depth is ray-cast exactly: the ray X_C = Z·p (p = K⁻¹(k, l, 1)) is c_W + Z·R_WC·p in W,
/// so the ray parameter of the first hit is the depth Z itself.

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "nav/floor_plane.h"

namespace fbn::nav::test {

inline constexpr double kCameraHeight_m = 0.5;
inline constexpr double kCameraTilt_rad = 30.0 * std::numbers::pi / 180.0;

/// An axis-aligned box of W: [min, max] per axis, resting on the floor when min.z() = 0.
struct AlignedBox {
  Eigen::Vector3d min_W, max_W;
};

/// X_WC of a camera at (0, 0, kCameraHeight_m) looking along +x of W, tilted down by the tilt.
inline Eigen::Isometry3d CameraPose() {
  const double c = std::cos(kCameraTilt_rad), s = std::sin(kCameraTilt_rad);
  Eigen::Matrix3d R_WC;
  R_WC.col(0) = Eigen::Vector3d(0.0, -1.0, 0.0);  // x_C: right
  R_WC.col(1) = Eigen::Vector3d(-s, 0.0, -c);     // y_C: down
  R_WC.col(2) = Eigen::Vector3d(c, 0.0, -s);      // z_C: the optical axis
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = R_WC;
  X_WC.translation() = Eigen::Vector3d(0.0, 0.0, kCameraHeight_m);
  return X_WC;
}

/// The ray parameter (= depth Z) where c + t·d enters the box (+inf when it misses) and the
/// axis (0 x, 1 y, 2 z) of the face it enters through.
inline std::pair<double, int> HitBox(const Eigen::Vector3d& c, const Eigen::Vector3d& d,
                                     const AlignedBox& box) {
  constexpr double kMiss = std::numeric_limits<double>::infinity();
  double t_in = 0.0, t_out = kMiss;
  int axis = -1;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) {
      if (c[i] < box.min_W[i] || c[i] > box.max_W[i]) return {kMiss, -1};
      continue;
    }
    double t0 = (box.min_W[i] - c[i]) / d[i], t1 = (box.max_W[i] - c[i]) / d[i];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_in) {
      t_in = t0;
      axis = i;
    }
    t_out = std::min(t_out, t1);
  }
  return t_in <= t_out ? std::pair{t_in, axis} : std::pair{kMiss, -1};
}

/// Which surface a pixel sees.
enum class Hit { kNone, kFloor, kBox };

struct SyntheticView {
  cv::Mat depth_m;                     ///< CV_32FC1, kInvalidDepth_m where the ray meets nothing
  std::vector<std::vector<Hit>> hit;   ///< [l][k]
  std::vector<std::vector<int>> box;   ///< [l][k] index of the box hit, −1 otherwise
  std::vector<std::vector<int>> face;  ///< [l][k] axis of the box face hit, −1 otherwise
};

/// Ray-casts the floor (up to max_depth_m) and the boxes.
inline SyntheticView RayCast(const PinholeCamera& camera, const Eigen::Isometry3d& X_WC,
                             const std::vector<AlignedBox>& boxes, double max_depth_m) {
  SyntheticView view;
  view.depth_m =
      cv::Mat(camera.height_px(), camera.width_px(), CV_32FC1, cv::Scalar(kInvalidDepth_m));
  view.hit.assign(camera.height_px(), std::vector<Hit>(camera.width_px(), Hit::kNone));
  view.box.assign(camera.height_px(), std::vector<int>(camera.width_px(), -1));
  view.face = view.box;
  const Eigen::Vector3d c = X_WC.translation();
  for (int l = 0; l < camera.height_px(); ++l) {
    for (int k = 0; k < camera.width_px(); ++k) {
      const Eigen::Vector3d d = X_WC.linear() * camera.Normalized(k, l);
      double best = d.z() < 0.0 ? -c.z() / d.z() : std::numeric_limits<double>::infinity();
      Hit hit = best <= max_depth_m ? Hit::kFloor : Hit::kNone;
      if (hit == Hit::kNone) best = std::numeric_limits<double>::infinity();
      for (std::size_t b = 0; b < boxes.size(); ++b) {
        const auto [t, axis] = HitBox(c, d, boxes[b]);
        if (t < best) {
          best = t;
          hit = Hit::kBox;
          view.box[l][k] = static_cast<int>(b);
          view.face[l][k] = axis;
        }
      }
      view.hit[l][k] = hit;
      if (hit != Hit::kNone) view.depth_m.at<float>(l, k) = static_cast<float>(best);
    }
  }
  return view;
}

}  // namespace fbn::nav::test
