#include "nav/calibration.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace fbn::nav {
namespace {

// WAT-902A: 1/2" interline CCD, nominal active area, and the short CS lens of the paper's rig
// (derived in docs/camera.md).
constexpr double kWat902aSensorWidth_m = 6.4e-3;
constexpr double kWat902aSensorHeight_m = 4.8e-3;
constexpr double kWat902aFocalLength_m = 3.6e-3;

bool PositiveFinite(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

PinholeCamera::PinholeCamera(int width_px, int height_px, double alpha_x_px, double alpha_y_px,
                             double c_x_px, double c_y_px)
    : width_px_(width_px),
      height_px_(height_px),
      alpha_x_px_(alpha_x_px),
      alpha_y_px_(alpha_y_px),
      c_x_px_(c_x_px),
      c_y_px_(c_y_px) {
  if (width_px <= 0 || height_px <= 0) {
    throw std::invalid_argument("camera image size must be positive, got " +
                                std::to_string(width_px) + "x" + std::to_string(height_px));
  }
  if (!PositiveFinite(alpha_x_px) || !PositiveFinite(alpha_y_px)) {
    throw std::invalid_argument("camera focal lengths alpha_x, alpha_y must be positive");
  }
  if (!std::isfinite(c_x_px) || !std::isfinite(c_y_px)) {
    throw std::invalid_argument("camera principal point must be finite");
  }
}

PinholeCamera PinholeCamera::FromDataSheet(int width_px, int height_px, double focal_length_m,
                                           double sensor_width_m, double sensor_height_m) {
  if (!PositiveFinite(focal_length_m) || !PositiveFinite(sensor_width_m) ||
      !PositiveFinite(sensor_height_m)) {
    throw std::invalid_argument("focal length and sensor size must be positive");
  }
  return PinholeCamera(width_px, height_px, focal_length_m * width_px / sensor_width_m,
                       focal_length_m * height_px / sensor_height_m, 0.5 * (width_px - 1),
                       0.5 * (height_px - 1));
}

PinholeCamera PinholeCamera::Wat902a(int width_px, int height_px) {
  return FromDataSheet(width_px, height_px, kWat902aFocalLength_m, kWat902aSensorWidth_m,
                       kWat902aSensorHeight_m);
}

PinholeCamera PinholeCamera::FromModelName(const std::string& model, int width_px, int height_px) {
  if (model == "WAT-902A") return Wat902a(width_px, height_px);
  throw std::invalid_argument("unknown camera model '" + model + "' (known: WAT-902A)");
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d K;
  K << alpha_x_px_, 0.0, c_x_px_, 0.0, alpha_y_px_, c_y_px_, 0.0, 0.0, 1.0;
  return K;
}

Eigen::Matrix3d PinholeCamera::K_inv() const {
  Eigen::Matrix3d K_inv;
  K_inv << 1.0 / alpha_x_px_, 0.0, -c_x_px_ / alpha_x_px_, 0.0, 1.0 / alpha_y_px_,
      -c_y_px_ / alpha_y_px_, 0.0, 0.0, 1.0;
  return K_inv;
}

double PinholeCamera::hfov_rad() const {
  return std::atan((c_x_px_ + 0.5) / alpha_x_px_) +
         std::atan((width_px_ - 0.5 - c_x_px_) / alpha_x_px_);
}

double PinholeCamera::vfov_rad() const {
  return std::atan((c_y_px_ + 0.5) / alpha_y_px_) +
         std::atan((height_px_ - 0.5 - c_y_px_) / alpha_y_px_);
}

void PinholeCamera::AbortBehindCamera(double z) {
  std::fprintf(stderr, "PinholeCamera::Project: point behind the camera (z = %g)\n", z);
  std::abort();
}

bool PinholeCamera::Contains(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= -0.5 && pixel.x() <= width_px_ - 0.5 && pixel.y() >= -0.5 &&
         pixel.y() <= height_px_ - 0.5;
}

PinholeCamera PinholeCamera::Resized(int width_px, int height_px) const {
  const double sx = static_cast<double>(width_px) / width_px_;
  const double sy = static_cast<double>(height_px) / height_px_;
  // Pixel-centre convention: edge −0.5 maps to −0.5, so c' = (c + 0.5)·s − 0.5.
  return PinholeCamera(width_px, height_px, alpha_x_px_ * sx, alpha_y_px_ * sy,
                       (c_x_px_ + 0.5) * sx - 0.5, (c_y_px_ + 0.5) * sy - 0.5);
}

}  // namespace fbn::nav
