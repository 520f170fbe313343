#include "nav/floor_plane.h"

#include <cmath>
#include <stdexcept>

namespace fbn::nav {

FloorPlane FloorPlane::FromCameraPose(const Eigen::Isometry3d& X_WC) {
  const Eigen::Matrix3d R_CW = X_WC.rotation().transpose();
  const Eigen::Vector3d n_C = R_CW * Eigen::Vector3d::UnitZ();
  // The point of the floor straight below the camera, in C.
  const Eigen::Vector3d p_WF_W(X_WC.translation().x(), X_WC.translation().y(), 0.0);
  const Eigen::Vector3d p_CF_C = R_CW * (p_WF_W - X_WC.translation());
  return FloorPlane(n_C, p_CF_C);
}

FloorPlane::FloorPlane(const Eigen::Vector3d& n_C, const Eigen::Vector3d& p_CF_C) {
  const double norm = n_C.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) {
    throw std::invalid_argument("floor normal must be a finite non-zero vector");
  }
  n_C_ = n_C / norm;
  n_dot_p_floor_m_ = n_C_.dot(p_CF_C);
}

cv::Mat FloorPlane::DepthMap(const PinholeCamera& camera, double max_depth_m) const {
  cv::Mat depth(camera.height_px(), camera.width_px(), CV_32FC1);
  for (int l = 0; l < depth.rows; ++l) {
    float* row = depth.ptr<float>(l);
    for (int k = 0; k < depth.cols; ++k) {
      const double z = Depth(camera.Normalized(k, l));
      row[k] = (z > 0.0 && z <= max_depth_m) ? static_cast<float>(z) : kInvalidDepth_m;
    }
  }
  return depth;
}

}  // namespace fbn::nav
