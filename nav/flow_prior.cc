#include "nav/flow_prior.h"

#include <limits>

namespace fbn::nav {

cv::Mat FloorPriorFlow(const PinholeCamera& camera, const FloorPlane& floor,
                       const Eigen::Isometry3d& X_C2C1, double max_depth_m) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const Eigen::Matrix3d R = X_C2C1.rotation();
  const Eigen::Vector3d T = X_C2C1.translation();
  cv::Mat flow(camera.height_px(), camera.width_px(), CV_32FC2);
  for (int l = 0; l < flow.rows; ++l) {
    cv::Vec2f* row = flow.ptr<cv::Vec2f>(l);
    for (int k = 0; k < flow.cols; ++k) {
      const Eigen::Vector3d p = camera.Normalized(k, l);
      const double z = floor.Depth(p);
      // A point at infinity moves by the rotation only: X₂ ∝ R·p.
      const Eigen::Vector3d X2 =
          (z > 0.0 && z <= max_depth_m) ? Eigen::Vector3d(R * (z * p) + T) : Eigen::Vector3d(R * p);
      if (!(X2.z() > 0.0)) {
        row[k] = cv::Vec2f(nan, nan);
        continue;
      }
      const Eigen::Vector2d q = camera.Project(X2);
      row[k] = cv::Vec2f(static_cast<float>(q.x() - k), static_cast<float>(q.y() - l));
    }
  }
  return flow;
}

}  // namespace fbn::nav
