#include "nav/flow_prior.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <vector>

#include <opencv2/core/utility.hpp>

namespace fbn::nav {
namespace {

/// The motion, the floor and the intrinsics as plain numbers, for the row loop.
struct PriorTerms {
  double r[3][3];  ///< R, row by row
  double t[3];     ///< T
  double n[3];     ///< the floor normal N in C1
  double n_dot_p_floor_m;
  double max_depth_m;
  double ax, ay, cx, cy;
};

/// Columns k0 … k0 + w − 1 of row l (normalized y) of the prior: (u, v) pairs into out[2k],
/// out[2k + 1] for k < w, with x_of_k[k] the normalized x of column k0 + k. Each pixel takes the
/// arithmetic of FloorPlane::Depth, Eigen's R·X + T and PinholeCamera::Project, in their order
/// (SSE2 Eigen 3.4, checked bit by bit against them): the 3-term dot product of Depth and rows 0
/// and 1 of R·X, one vector packet, are (a₀b₀ + a₁b₁) + a₂b₂; row 2, the scalar remainder, is a₀b₀
/// + (a₁b₁ + a₂b₂). The ray's third coordinate 1 makes a₂·1 = a₂.
void PriorRow(const PriorTerms& m, const double* __restrict x_of_k, double y, int l, int k0, int w,
              float* __restrict out) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double ry[3] = {m.r[0][1] * y, m.r[1][1] * y, m.r[2][1] * y};
  const double ny = m.n[1] * y;
  for (int k = 0; k < w; ++k) {
    const double x = x_of_k[k];
    const double denom = (m.n[0] * x + ny) + m.n[2];
    const double z = m.n_dot_p_floor_m / denom;
    // FloorPlane::Depth is 0 (invalid) for denom = 0 or z ≤ 0; the prior takes 0 < z ≤ max.
    const bool floor = denom != 0.0 && z > 0.0 && z <= m.max_depth_m;
    double X2[3];
    if (floor) {
      const double zx = z * x, zy = z * y;
      for (int i = 0; i < 2; ++i) {
        X2[i] = ((m.r[i][0] * zx + m.r[i][1] * zy) + m.r[i][2] * z) + m.t[i];
      }
      X2[2] = (m.r[2][0] * zx + (m.r[2][1] * zy + m.r[2][2] * z)) + m.t[2];
    } else {
      for (int i = 0; i < 2; ++i) X2[i] = (m.r[i][0] * x + ry[i]) + m.r[i][2];
      X2[2] = m.r[2][0] * x + (ry[2] + m.r[2][2]);
    }
    if (!(X2[2] > 0.0)) {
      out[2 * k] = nan;
      out[2 * k + 1] = nan;
      continue;
    }
    out[2 * k] = static_cast<float>((m.ax * X2[0] / X2[2] + m.cx) - (k0 + k));
    out[2 * k + 1] = static_cast<float>((m.ay * X2[1] / X2[2] + m.cy) - l);
  }
}

}  // namespace

cv::Mat FloorPriorFlow(const PinholeCamera& camera, const FloorPlane& floor,
                       const Eigen::Isometry3d& X_C2C1, double max_depth_m) {
  return FloorPriorFlow(camera, floor, X_C2C1, max_depth_m, cv::Mat());
}

cv::Mat FloorPriorFlow(const PinholeCamera& camera, const FloorPlane& floor,
                       const Eigen::Isometry3d& X_C2C1, double max_depth_m, const cv::Mat& where) {
  if (!where.empty() && (where.type() != CV_8UC1 || where.cols != camera.width_px() ||
                         where.rows != camera.height_px())) {
    throw std::invalid_argument("FloorPriorFlow: `where` must be CV_8UC1 of the camera's size");
  }
  const Eigen::Matrix3d R = X_C2C1.rotation();
  const Eigen::Vector3d T = X_C2C1.translation();
  PriorTerms m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m.r[i][j] = R(i, j);
    m.t[i] = T(i);
    m.n[i] = floor.normal_C()(i);
  }
  m.n_dot_p_floor_m = floor.n_dot_p_floor_m();
  m.max_depth_m = max_depth_m;
  m.ax = camera.alpha_x_px();
  m.ay = camera.alpha_y_px();
  m.cx = camera.c_x_px();
  m.cy = camera.c_y_px();
  cv::Mat flow(camera.height_px(), camera.width_px(), CV_32FC2);
  // K⁻¹(k, l, 1) has x from the column and y from the row: tabulated once.
  std::vector<double> x_of_k(flow.cols);
  for (int k = 0; k < flow.cols; ++k) x_of_k[k] = camera.Normalized(k, 0).x();
  // Every pixel on its own: rows may go to different threads, the same bytes. Many small ranges
  // (cv::parallel_for_'s default): a second thread that wakes late holds nothing up.
  cv::parallel_for_(cv::Range(0, flow.rows), [&](const cv::Range& rows) {
    for (int l = rows.start; l < rows.end; ++l) {
      float* out = flow.ptr<float>(l);
      int k0 = 0, k1 = flow.cols;  // the row's span [k0, k1)
      if (!where.empty()) {
        const unsigned char* w = where.ptr(l);
        while (k0 < flow.cols && w[k0] == 0) ++k0;
        while (k1 > k0 && w[k1 - 1] == 0) --k1;
        std::fill(out, out + 2 * k0, std::numeric_limits<float>::quiet_NaN());
        std::fill(out + 2 * k1, out + 2 * flow.cols, std::numeric_limits<float>::quiet_NaN());
      }
      if (k1 > k0) {
        PriorRow(m, x_of_k.data() + k0, camera.Normalized(0, l).y(), l, k0, k1 - k0, out + 2 * k0);
      }
    }
  });
  return flow;
}

}  // namespace fbn::nav
