#pragma once
/// @file
/// The camera's motion between the two views, refined from the flow of the known floor.
///
/// Depth by eq. 2.4 needs the motion (R, T) of X₂ = R·X₁ + T to a small fraction of the
/// parallax: a 5 cm baseline moves a floor point 2 m away by α·T/Z ≈ 4.5 px, while an odometry
/// heading error of 0.01 rad alone shifts every pixel by α·0.01 ≈ 1.8 px. The floor plane of
/// eq. 2.3 is known (the camera is screwed to the robot at a known height and tilt), so the
/// floor's image motion is the homography H = R + T·Nᵀ/(N·P_floor), and H fixes all six degrees
/// of freedom of (R, T) — including the metric scale of T. This stage fits them by robust
/// Gauss–Newton on a grid of pixels whose floor depth (eq. 2.3) is within reach, starting from
/// the odometry's motion: for each pixel p with floor depth Z, X₁ = Z·p, the predicted position
/// is π(R·X₁ + T) and the residual is its distance, in pixels, from p + u(p). Pixels on
/// obstacles do not follow the floor; Cauchy weights w = 1 / (1 + (r/c)²) make them outliers.
///
/// Contract: the fit is only accepted when enough pixels agree with it (inlier fraction and
/// count below); otherwise the odometry's motion comes back unchanged with `refined` false.

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "nav/calibration.h"
#include "nav/floor_plane.h"

namespace fbn::nav {

struct FloorMotionOptions {
  /// Pixels are sampled on a grid of this pitch.
  int sample_stride_px = 4;
  /// Only pixels whose floor depth (eq. 2.3) is at most this far are used, metres: the far
  /// floor has little parallax and its flow says little about T.
  double max_floor_depth_m = 4.0;
  /// Scale c of the Cauchy weights, pixels.
  double cauchy_scale_px = 0.5;
  /// At most this many Cauchy-weighted Gauss–Newton iterations (each re-weights); three
  /// unweighted ones on the inliers follow.
  int iterations = 12;
  /// The weighted iterations stop once an update (ω, t) is shorter than this (radians and
  /// metres in one vector): they shrink about fivefold an iteration, and the unweighted ones
  /// that follow move the motion by ~1e-4 again, so iterating the weights further is wasted.
  double convergence_tolerance = 1e-6;
  /// A pixel is an inlier of the fit when its residual is at most this, pixels.
  double inlier_threshold_px = 0.75;
  /// The fit is accepted only with at least this fraction and this number of inliers.
  double min_inlier_fraction = 0.3;
  int min_inliers = 200;

  /// Calls visit(key, field) for every field of `self` (an options object, const or not) in
  /// declaration order, the key being the field's name: the settings file's keys
  /// (robot/navigator/navigator_settings.h).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("sample_stride_px", self.sample_stride_px);
    visit("max_floor_depth_m", self.max_floor_depth_m);
    visit("cauchy_scale_px", self.cauchy_scale_px);
    visit("iterations", self.iterations);
    visit("convergence_tolerance", self.convergence_tolerance);
    visit("inlier_threshold_px", self.inlier_threshold_px);
    visit("min_inlier_fraction", self.min_inlier_fraction);
    visit("min_inliers", self.min_inliers);
  }

  /// Every invalid field with its value, one per line; empty when usable.
  std::string Problems() const;
  /// Throws std::invalid_argument with Problems() unless it is empty.
  void Validate() const;
};

struct FloorMotion {
  Eigen::Isometry3d X_C2C1 = Eigen::Isometry3d::Identity();  ///< X₂ = R·X₁ + T
  bool refined = false;        ///< false: X_C2C1 is the odometry's, unchanged
  int samples = 0;             ///< pixels used
  int inliers = 0;             ///< pixels within inlier_threshold_px of the fit
  double inlier_rms_px = 0.0;  ///< RMS residual of the inliers
};

/// Refines the odometry's X_C2C1 from the flow (CV_32FC2, view 1 → view 2, NaN = unknown) of
/// the floor seen by `camera` from view 1 (`floor`). Throws std::invalid_argument when the flow
/// is not CV_32FC2 of the camera's size or the options are invalid. Threads: each pass sums its
/// samples' terms in fixed blocks of consecutive samples, in order within a block, and the
/// blocks' sums in block order; blocks are split over cv::parallel_for_ (OpenCV's thread count),
/// so any count gives the same bits.
FloorMotion RefineMotionOnFloor(const cv::Mat& flow, const PinholeCamera& camera,
                                const FloorPlane& floor, const Eigen::Isometry3d& X_C2C1_odometry,
                                const FloorMotionOptions& options = {});

}  // namespace fbn::nav
