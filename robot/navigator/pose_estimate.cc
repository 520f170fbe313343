#include "robot/navigator/pose_estimate.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace fbn::robot {
namespace {

/// A variance's floor, so that a component nothing moved in still has a finite weight.
constexpr double kMinVariance = 1e-12;

}  // namespace

std::string PoseCorrectionOptions::Problems() const {
  std::ostringstream p;
  auto positive = [&](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) p << name << " must be finite and > 0, is " << v << "\n";
  };
  positive(odometry_translation_sigma_m, "odometry_translation_sigma_m");
  positive(odometry_rotation_sigma_rad, "odometry_rotation_sigma_rad");
  positive(visual_translation_sigma_m, "visual_translation_sigma_m");
  positive(visual_rotation_sigma_rad, "visual_rotation_sigma_rad");
  positive(gate_sigmas, "gate_sigmas");
  return p.str();
}

const char* ToString(FusionResult result) {
  switch (result) {
    case FusionResult::kFused:
      return "fused";
    case FusionResult::kRejected:
      return "rejected";
    case FusionResult::kDisabled:
      return "disabled";
  }
  return "?";
}

PoseEstimate::PoseEstimate(const PoseCorrectionOptions& options) : options_(options) {
  const std::string problems = options.Problems();
  if (!problems.empty()) throw std::invalid_argument("bad PoseCorrectionOptions:\n" + problems);
}

nav::Pose2 PoseEstimate::Corrected(const nav::Pose2& odometry_W) const {
  return nav::PoseToWorld(correction_, odometry_W);
}

void PoseEstimate::Begin(const nav::Pose2& odometry_W) {
  begin_odometry_W_ = odometry_W;
  travelled_m_ = 0.0;
  turned_rad_ = 0.0;
}

void PoseEstimate::Travelled(const nav::Pose2& before_W, const nav::Pose2& after_W) {
  travelled_m_ += std::hypot(after_W.x_m - before_W.x_m, after_W.y_m - before_W.y_m);
  turned_rad_ += std::abs(nav::WrapAngle(after_W.yaw_rad - before_W.yaw_rad));
}

FusionResult PoseEstimate::FuseIncrement(const nav::Pose2& odometry_W,
                                         const nav::Pose2& measured_B1, double sigma_m,
                                         double sigma_rad) {
  if (!options_.enabled) return FusionResult::kDisabled;
  const nav::Pose2 odometry_B1 = nav::PoseInFrame(begin_odometry_W_, odometry_W);
  const double var_t =
      options_.odometry_translation_sigma_m * options_.odometry_translation_sigma_m * travelled_m_ +
      kMinVariance;
  const double var_r =
      options_.odometry_rotation_sigma_rad * options_.odometry_rotation_sigma_rad * turned_rad_ +
      kMinVariance;
  const double vis_t = sigma_m * sigma_m;
  const double vis_r = sigma_rad * sigma_rad;
  const double dx = measured_B1.x_m - odometry_B1.x_m, dy = measured_B1.y_m - odometry_B1.y_m;
  const double dyaw = nav::WrapAngle(measured_B1.yaw_rad - odometry_B1.yaw_rad);
  const double gate = options_.gate_sigmas;
  if (std::abs(dx) > gate * std::sqrt(var_t + vis_t) ||
      std::abs(dy) > gate * std::sqrt(var_t + vis_t) ||
      std::abs(dyaw) > gate * std::sqrt(var_r + vis_r)) {
    return FusionResult::kRejected;
  }
  // The weighted mean, as a step from the odometry's increment toward the measured one.
  const double w_t = var_t / (var_t + vis_t), w_r = var_r / (var_r + vis_r);
  const nav::Pose2 fused_B1{odometry_B1.x_m + w_t * dx, odometry_B1.y_m + w_t * dy,
                            odometry_B1.yaw_rad + w_r * dyaw};
  // C' ∘ odometry_W = C ∘ begin ∘ fused  ⇒  C' = (C ∘ begin ∘ fused) ∘ odometry_W⁻¹.
  const nav::Pose2 corrected_W = nav::PoseToWorld(Corrected(begin_odometry_W_), fused_B1);
  const nav::Pose2 origin_in_odometry = nav::PoseInFrame(odometry_W, nav::Pose2{});
  correction_ = nav::PoseToWorld(corrected_W, origin_in_odometry);
  correction_.yaw_rad = nav::WrapAngle(correction_.yaw_rad);
  return FusionResult::kFused;
}

nav::Pose2 RobotMotionOfCamera(const Eigen::Isometry3d& X_C2C1, const Eigen::Isometry3d& X_BC) {
  const Eigen::Isometry3d X_B1B2 = X_BC * X_C2C1.inverse() * X_BC.inverse();
  const Eigen::Matrix3d& R = X_B1B2.linear();
  return {X_B1B2.translation().x(), X_B1B2.translation().y(), std::atan2(R(1, 0), R(0, 0))};
}

}  // namespace fbn::robot
