#pragma once
/// @file
/// Stage 1 of the FBN pipeline, camera calibration (paper section 2.1, eq. 2.1).
///
/// A distortionless pinhole. Pixel coordinates p_raw = (k, l, 1) have k the column (right) and
/// l the row (down), origin at the centre of the top-left pixel. Normalized camera coordinates
/// p = (x, y, 1) = K⁻¹·p_raw live in the camera optical frame C (z forward, x right, y down),
/// with
///
///         | α_x  0   c_x |
///     K = |  0  α_y  c_y |          (eq. 2.1, written as p_raw = K·p)
///         |  0   0    1  |
///
/// The renderer (sim) and the navigation core use this one type, so intrinsics have one truth.

#include <string>

#include <Eigen/Core>

namespace fbn::nav {

/// A pinhole camera: image size and the four parameters of eq. 2.1, in pixels.
class PinholeCamera {
 public:
  /// Throws std::invalid_argument unless sizes and focal lengths are positive and finite.
  PinholeCamera(int width_px, int height_px, double alpha_x_px, double alpha_y_px, double c_x_px,
                double c_y_px);

  /// From a data sheet: a sensor of sensor_width_m × sensor_height_m imaged whole onto
  /// width_px × height_px, a lens of focal_length_m; α_x = f·W/w, α_y = f·H/h, principal point
  /// at the image centre ((W−1)/2, (H−1)/2) in the pixel-centre convention.
  static PinholeCamera FromDataSheet(int width_px, int height_px, double focal_length_m,
                                     double sensor_width_m, double sensor_height_m);

  /// The Watec WAT-902A with the defaults derived in docs/camera.md: 1/2" CCD (6.4 × 4.8 mm),
  /// 3.6 mm lens, monochrome, no distortion. 320×240 gives α = 180 px, c = (159.5, 119.5).
  static PinholeCamera Wat902a(int width_px = 320, int height_px = 240);

  /// A camera by model name ("WAT-902A"); throws std::invalid_argument for an unknown name.
  static PinholeCamera FromModelName(const std::string& model, int width_px, int height_px);

  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  double alpha_x_px() const { return alpha_x_px_; }
  double alpha_y_px() const { return alpha_y_px_; }
  double c_x_px() const { return c_x_px_; }
  double c_y_px() const { return c_y_px_; }

  /// K of eq. 2.1 (pixels from normalized coordinates) and its inverse.
  Eigen::Matrix3d K() const;
  Eigen::Matrix3d K_inv() const;

  /// Horizontal and vertical field of view across the image edges, in radians.
  double hfov_rad() const;
  double vfov_rad() const;

  /// p = K⁻¹·(k, l, 1): the normalized ray (z = 1) through pixel (k, l), in frame C. Inline: the
  /// stages call it per pixel.
  Eigen::Vector3d Normalized(double k_px, double l_px) const {
    return {(k_px - c_x_px_) / alpha_x_px_, (l_px - c_y_px_) / alpha_y_px_, 1.0};
  }
  Eigen::Vector3d Normalized(const Eigen::Vector2d& pixel) const {
    return Normalized(pixel.x(), pixel.y());
  }

  /// (k, l) of a point p_CQ_C in frame C: (α_x·x / z + c_x, α_y·y / z + c_y). Precondition:
  /// p_CQ_C.z() > 0 (aborts otherwise). Inline: the stages call it per pixel.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_CQ_C) const {
    if (!(p_CQ_C.z() > 0.0)) AbortBehindCamera(p_CQ_C.z());
    return {alpha_x_px_ * p_CQ_C.x() / p_CQ_C.z() + c_x_px_,
            alpha_y_px_ * p_CQ_C.y() / p_CQ_C.z() + c_y_px_};
  }

  /// True when (k, l) lies inside the image, pixel edges included: −0.5 ≤ k ≤ W − 0.5, same for l.
  bool Contains(const Eigen::Vector2d& pixel) const;

  /// The same camera at another resolution (scales α and c; keeps the field of view).
  PinholeCamera Resized(int width_px, int height_px) const;

 private:
  /// Project's failed precondition: says so on stderr and aborts.
  [[noreturn]] static void AbortBehindCamera(double z);

  int width_px_;
  int height_px_;
  double alpha_x_px_;
  double alpha_y_px_;
  double c_x_px_;
  double c_y_px_;
};

}  // namespace fbn::nav
