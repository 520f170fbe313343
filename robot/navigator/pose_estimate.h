#pragma once
/// @file
/// Where the navigator is: the wheel odometry corrected by what the views saw of the floor.
///
/// The odometry drifts: its noise is a random walk, of standard deviation σ_t·√s after s metres
/// translated and σ_r·√θ after θ radians turned (docs/simulator.md). Every imaging cycle measures
/// the robot's motion between its two views from the floor's flow (nav/floor_motion.h: the
/// floor homography's R, T, to about a milliradian and a millimetre), and that motion includes
/// the baseline move's two quarter turns, the largest rotation of a cycle. PoseEstimate fuses
/// such a measured increment u_v with the odometry's increment u_o over the same stretch, each
/// component as a weighted mean with the stated variances,
///
///     u = (u_o / σ_o² + u_v / σ_v²) / (1 / σ_o² + 1 / σ_v²),
///     σ_o² = σ_t²·s (x and y), σ_r²·θ (yaw);   σ_v² = the measurement's stated variance,
///
/// (s, θ: translation and rotation travelled since the increment began, as the odometry counts
/// them), rejects u_v when any component differs from u_o by more than gate_sigmas·√(σ_o² + σ_v²),
/// and keeps the result as a correction C with pose = C ∘ odometry, so that later odometry
/// increments add to the corrected pose.

#include <string>

#include "nav/pose2.h"

namespace fbn::robot {

struct PoseCorrectionOptions {
  /// Fuse the views' measured motion with the odometry; false (the default until the policy
  /// holds with it on the library's default seeds): the odometry alone.
  bool enabled = false;
  /// The odometry noise assumed: σ_t, metres per √m translated, and σ_r, radians per √rad
  /// turned (a B12's encoders: about 1 cm per √m and 0.01 rad per √rad).
  double odometry_translation_sigma_m = 0.02;
  double odometry_rotation_sigma_rad = 0.02;
  /// The floor-motion fit's noise per measured increment between a cycle's two views:
  /// position, metres, and heading, radians.
  double visual_translation_sigma_m = 0.005;
  double visual_rotation_sigma_rad = 0.003;
  /// A measured increment farther than this many combined standard deviations from the
  /// odometry's, in any component, is rejected as a failed fit.
  double gate_sigmas = 6.0;

  /// Calls visit(key, field) for every field of `self` in declaration order (the settings
  /// file's keys, robot/navigator/navigator_settings.h).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("enabled", self.enabled);
    visit("odometry_translation_sigma_m", self.odometry_translation_sigma_m);
    visit("odometry_rotation_sigma_rad", self.odometry_rotation_sigma_rad);
    visit("visual_translation_sigma_m", self.visual_translation_sigma_m);
    visit("visual_rotation_sigma_rad", self.visual_rotation_sigma_rad);
    visit("gate_sigmas", self.gate_sigmas);
  }

  /// Every invalid field with its value, one per line; empty when usable.
  std::string Problems() const;
};

/// What FuseIncrement did with a measurement.
enum class FusionResult {
  kFused,     ///< the correction now holds the fused increment
  kRejected,  ///< outside the gate: the odometry's increment stands
  kDisabled,  ///< PoseCorrectionOptions::enabled is false
};
const char* ToString(FusionResult result);

class PoseEstimate {
 public:
  /// Throws std::invalid_argument unless options.Problems() is empty.
  explicit PoseEstimate(const PoseCorrectionOptions& options);

  /// The corrected pose of an odometry pose: C ∘ odometry_W.
  nav::Pose2 Corrected(const nav::Pose2& odometry_W) const;

  /// Starts an increment at this odometry pose (view one).
  void Begin(const nav::Pose2& odometry_W);
  /// Counts a motion the odometry made, from `before` to `after`, into the travelled amounts
  /// of the increment begun (translation |Δs|, rotation |Δyaw|).
  void Travelled(const nav::Pose2& before_W, const nav::Pose2& after_W);
  /// Fuses the increment measured from the views — the robot's motion from the frame B1 it was
  /// in at Begin to B2, given in B1, with the stated noise (metres, radians) — with the
  /// odometry's increment from Begin to `odometry_W`.
  FusionResult FuseIncrement(const nav::Pose2& odometry_W, const nav::Pose2& measured_B1,
                             double sigma_m, double sigma_rad);

  /// The correction C: the corrected pose of the odometry's origin.
  const nav::Pose2& correction() const { return correction_; }

 private:
  PoseCorrectionOptions options_;
  nav::Pose2 correction_;
  nav::Pose2 begin_odometry_W_;
  double travelled_m_ = 0.0;
  double turned_rad_ = 0.0;
};

/// The planar robot motion B1 → B2, given in B1, of a camera motion X_C2C1 (a point's
/// coordinates in C2 from those in C1) with the camera at X_BC on the robot: X_B1B2 =
/// X_BC · X_C2C1⁻¹ · X_BC⁻¹, projected on the floor (translation x, y; yaw about z).
nav::Pose2 RobotMotionOfCamera(const Eigen::Isometry3d& X_C2C1, const Eigen::Isometry3d& X_BC);

}  // namespace fbn::robot
