#pragma once
/// @file
/// The known floor plane and its depth map (paper eq. 2.3).
///
/// The floor is the plane z = 0 of the world frame W (REP-103, z up). Seen from the camera
/// optical frame C it is {X_C : N·X_C = N·P_floor} with N the unit floor normal (pointing up,
/// towards the camera) and P_floor any floor point, both expressed in C. For the normalized ray
/// p = (x, y, 1) of a pixel, the depth of its floor point is
///
///     Z = (N · P_floor) / (N · p)                                   (eq. 2.3)
///
/// valid when Z > 0 (the ray meets the floor in front of the camera).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "nav/calibration.h"

namespace fbn::nav {

/// Depth sentinel for "no return / unknown" in CV_32F depth maps (metres). PNG depth uses 0 too.
inline constexpr float kInvalidDepth_m = 0.0f;

class FloorPlane {
 public:
  /// The floor z = 0 of W seen from a camera at pose X_WC (camera C in world W).
  static FloorPlane FromCameraPose(const Eigen::Isometry3d& X_WC);

  /// From the normal N (any length, pointing towards the camera) and a floor point, both in C.
  FloorPlane(const Eigen::Vector3d& n_C, const Eigen::Vector3d& p_CF_C);

  const Eigen::Vector3d& normal_C() const { return n_C_; }
  /// N · P_floor: minus the camera's height above the floor, in metres.
  double n_dot_p_floor_m() const { return n_dot_p_floor_m_; }

  /// Eq. 2.3 for a normalized ray p_C (z = 1). Returns kInvalidDepth_m when the ray does not
  /// meet the floor in front of the camera. Inline: the stages call it per pixel.
  double Depth(const Eigen::Vector3d& p_C) const {
    const double denom = n_C_.dot(p_C);
    if (denom == 0.0) return kInvalidDepth_m;
    const double z = n_dot_p_floor_m_ / denom;
    return z > 0.0 ? z : kInvalidDepth_m;
  }

  /// Eq. 2.3 for every pixel: CV_32FC1, metres; kInvalidDepth_m above the horizon and beyond
  /// max_depth_m.
  cv::Mat DepthMap(const PinholeCamera& camera, double max_depth_m) const;

 private:
  Eigen::Vector3d n_C_;
  double n_dot_p_floor_m_;
};

}  // namespace fbn::nav
