#include "nav/depth.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/floor_plane.h"
#include "nav/row_ranges.h"

namespace fbn::nav {
namespace {

constexpr double kGreyScale = 1.0 / 255.0;
/// Relative gap between the parallax test's squares beyond which they decide it: far above the
/// rounding of either side (~1e-15).
constexpr double kParallaxSquaresMargin = 1e-9;

}  // namespace

std::string DepthOptions::Problems() const {
  std::ostringstream out;
  if (!(min_parallax_px >= 0.0) || !std::isfinite(min_parallax_px)) {
    out << "min_parallax_px must be finite and >= 0, is " << min_parallax_px << "\n";
  }
  if (!(min_texture_eigenvalue >= 0.0) || !std::isfinite(min_texture_eigenvalue)) {
    out << "min_texture_eigenvalue must be finite and >= 0, is " << min_texture_eigenvalue << "\n";
  }
  if (!(texture_window_sigma_px > 0.0) || !std::isfinite(texture_window_sigma_px)) {
    out << "texture_window_sigma_px must be finite and > 0, is " << texture_window_sigma_px << "\n";
  }
  if (!(texture_presmoothing_sigma_px >= 0.0) || !std::isfinite(texture_presmoothing_sigma_px)) {
    out << "texture_presmoothing_sigma_px must be finite and >= 0, is "
        << texture_presmoothing_sigma_px << "\n";
  }
  if (!(max_depth_m > 0.0)) out << "max_depth_m must be > 0, is " << max_depth_m << "\n";
  return out.str();
}

void DepthOptions::Validate() const {
  const std::string problems = Problems();
  if (!problems.empty()) throw std::invalid_argument("bad DepthOptions:\n" + problems);
}

cv::Mat TextureEigenvalue(const cv::Mat& image, double window_sigma_px,
                          double presmoothing_sigma_px, cv::Mat* larger) {
  // Every filter runs over bands of rows on different threads (ForRowRanges), each band reading the
  // rows around it from the whole image: the same bytes as the filter over the whole image.
  const cv::Size size = image.size();
  cv::Mat i(size, CV_32FC1);
  ForRowRanges(size.height, size.width, [&](const cv::Range& rows) {
    cv::Mat band = i.rowRange(rows);
    image.rowRange(rows).convertTo(band, CV_32F, kGreyScale);
  });
  if (presmoothing_sigma_px > 0.0) {
    cv::Mat smoothed(size, CV_32FC1);
    ForRowRanges(size.height, size.width, [&](const cv::Range& rows) {
      cv::Mat band = smoothed.rowRange(rows);
      cv::GaussianBlur(i.rowRange(rows), band, cv::Size(0, 0), presmoothing_sigma_px,
                       presmoothing_sigma_px, cv::BORDER_REPLICATE);
    });
    i = smoothed;
  }
  const cv::Mat kx = (cv::Mat_<float>(1, 5) << 1.0f / 12, -8.0f / 12, 0.0f, 8.0f / 12, -1.0f / 12);
  const cv::Mat ky = kx.t();
  // The derivatives and their products ix², ix·iy, iy², then the products' blurs.
  cv::Mat ix(size, CV_32FC1), iy(size, CV_32FC1);
  cv::Mat products[3] = {cv::Mat(size, CV_32FC1), cv::Mat(size, CV_32FC1), cv::Mat(size, CV_32FC1)};
  ForRowRanges(size.height, size.width, [&](const cv::Range& rows) {
    cv::Mat bx = ix.rowRange(rows), by = iy.rowRange(rows);
    cv::filter2D(i.rowRange(rows), bx, CV_32F, kx, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
    cv::filter2D(i.rowRange(rows), by, CV_32F, ky, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
    cv::Mat pa = products[0].rowRange(rows), pb = products[1].rowRange(rows),
            pc = products[2].rowRange(rows);
    cv::multiply(bx, bx, pa);
    cv::multiply(bx, by, pb);
    cv::multiply(by, by, pc);
  });
  cv::Mat a(size, CV_32FC1), b(size, CV_32FC1), c(size, CV_32FC1);
  ForRowRanges(size.height, size.width, [&](const cv::Range& rows) {
    cv::Mat* blurred[3] = {&a, &b, &c};
    for (int e = 0; e < 3; ++e) {
      cv::Mat band = blurred[e]->rowRange(rows);
      cv::GaussianBlur(products[e].rowRange(rows), band, cv::Size(0, 0), window_sigma_px,
                       window_sigma_px, cv::BORDER_REPLICATE);
    }
  });
  // Per pixel, in double: half_trace − √(¼·(a − c)² + b²), at least 0. The square roots of a row
  // as one Eigen array expression (vectorised; IEEE square roots, the same bits as std::sqrt).
  cv::Mat out(image.size(), CV_32FC1);
  if (larger != nullptr) larger->create(image.size(), CV_32FC1);
  cv::parallel_for_(cv::Range(0, out.rows), [&](const cv::Range& range) {
    Eigen::ArrayXd disc(out.cols);
    for (int l = range.start; l < range.end; ++l) {
      const float *ra = a.ptr<float>(l), *rb = b.ptr<float>(l), *rc = c.ptr<float>(l);
      const auto ja = Eigen::Map<const Eigen::ArrayXf>(ra, out.cols).cast<double>();
      const auto jb = Eigen::Map<const Eigen::ArrayXf>(rb, out.cols).cast<double>();
      const auto jc = Eigen::Map<const Eigen::ArrayXf>(rc, out.cols).cast<double>();
      disc = (0.25 * (ja - jc) * (ja - jc) + jb * jb).sqrt();
      float* o = out.ptr<float>(l);
      float* big = larger != nullptr ? larger->ptr<float>(l) : nullptr;
      for (int k = 0; k < out.cols; ++k) {
        const double half_trace = 0.5 * (static_cast<double>(ra[k]) + rc[k]);
        o[k] = static_cast<float>(std::max(0.0, half_trace - disc[k]));
        if (big != nullptr) big[k] = static_cast<float>(half_trace + disc[k]);
      }
    }
  });
  return out;
}

DepthMap DepthFromFlow(const cv::Mat& flow, const cv::Mat& image1, const PinholeCamera& camera,
                       const Eigen::Isometry3d& X_C2C1, const DepthOptions& options) {
  options.Validate();
  const cv::Size size(camera.width_px(), camera.height_px());
  if (flow.type() != CV_32FC2 || flow.size() != size) {
    throw std::invalid_argument("DepthFromFlow: flow must be CV_32FC2 of the camera's size");
  }
  if (image1.channels() != 1 || image1.size() != size) {
    throw std::invalid_argument(
        "DepthFromFlow: image 1 must be single-channel of the camera's size");
  }
  return DepthFromFlowAndTexture(flow,
                                 TextureEigenvalue(image1, options.texture_window_sigma_px,
                                                   options.texture_presmoothing_sigma_px),
                                 camera, X_C2C1, options);
}

DepthMap DepthFromFlowAndTexture(const cv::Mat& flow, cv::Mat texture, const PinholeCamera& camera,
                                 const Eigen::Isometry3d& X_C2C1, const DepthOptions& options) {
  options.Validate();
  const cv::Size size(camera.width_px(), camera.height_px());
  if (flow.type() != CV_32FC2 || flow.size() != size) {
    throw std::invalid_argument("DepthFromFlow: flow must be CV_32FC2 of the camera's size");
  }
  if (texture.type() != CV_32FC1 || texture.size() != size) {
    throw std::invalid_argument("DepthFromFlow: the texture must be CV_32FC1 of the camera's size");
  }
  const Eigen::Matrix3d R = X_C2C1.rotation();
  const Eigen::Vector3d T = X_C2C1.translation();
  DepthMap out;
  out.confidence = std::move(texture);
  out.depth_m = cv::Mat(size, CV_32FC1, cv::Scalar(kInvalidDepth_m));
  // K⁻¹(k, l, 1) has x from the column and y from the row: tabulated once.
  std::vector<double> x_of_k(size.width), y_of_l(size.height);
  for (int k = 0; k < size.width; ++k) x_of_k[k] = camera.Normalized(k, 0).x();
  for (int l = 0; l < size.height; ++l) y_of_l[l] = camera.Normalized(0, l).y();
  // The parallax α_x·‖c‖ / (‖p′‖·‖R·p‖), c = p′ × R·p, is only compared with min_parallax_px.
  // Its computation rounds a few times (units of 2⁻⁵³, relative), and so do the squares
  // α_x²·‖c‖² and min_parallax_px²·‖p′‖²·‖R·p‖²: where these differ by more than
  // kParallaxSquaresMargin (relative) they settle the comparison, without the square roots;
  // closer, the parallax itself is compared. (c.norm() is √ of the same c.squaredNorm().)
  const double alpha2 = camera.alpha_x_px() * camera.alpha_x_px();
  const double min_parallax2 = options.min_parallax_px * options.min_parallax_px;
  // Every pixel on its own: rows may go to different threads, the same bytes.
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& range) {
    for (int l = range.start; l < range.end; ++l) {
      const cv::Vec2f* f = flow.ptr<cv::Vec2f>(l);
      float* z_row = out.depth_m.ptr<float>(l);
      float* conf = out.confidence.ptr<float>(l);
      for (int k = 0; k < size.width; ++k) {
        const bool textured = conf[k] >= options.min_texture_eigenvalue;
        if (!textured || !std::isfinite(f[k][0]) || !std::isfinite(f[k][1])) {
          conf[k] = 0.0f;
          continue;
        }
        const Eigen::Vector3d Rp = R * Eigen::Vector3d(x_of_k[k], y_of_l[l], 1.0);
        const Eigen::Vector3d p2 = camera.Normalized(k + f[k][0], l + f[k][1]);
        const Eigen::Vector3d c = p2.cross(Rp);
        const double c_squared = c.squaredNorm();
        // The parallax test on squares where they settle it (see kParallaxSquaresMargin).
        const double a2c = alpha2 * c_squared;
        const double m2pr = min_parallax2 * (p2.squaredNorm() * Rp.squaredNorm());
        bool too_little_parallax;
        if (a2c * (1.0 + kParallaxSquaresMargin) < m2pr) {
          too_little_parallax = true;
        } else if (a2c > m2pr * (1.0 + kParallaxSquaresMargin)) {
          too_little_parallax = false;
        } else {
          const double parallax_px = camera.alpha_x_px() * c.norm() / (p2.norm() * Rp.norm());
          too_little_parallax = parallax_px < options.min_parallax_px;
        }
        if (too_little_parallax) {
          conf[k] = 0.0f;
          continue;
        }
        const double z = T.cross(p2).dot(c) / c_squared;
        if (!(z > 0.0) || z > options.max_depth_m) {
          conf[k] = 0.0f;
          continue;
        }
        z_row[k] = static_cast<float>(z);
      }
    }
  });
  return out;
}

}  // namespace fbn::nav
