#pragma once
/// @file
/// A fake HAL for testing the navigator's policy without the simulator: a robot whose motions
/// are exact and instantaneous (FakeRobot), with invisible posts that close a bump switch when
/// the robot's disc meets them, and a camera that sees a flat textured floor from the robot's
/// pose by the floor homography (FloorCamera): no Bullet, no OpenGL, no obstacles in view.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "nav/bump_switches.h"
#include "nav/floor_plane.h"
#include "nav/pose2.h"
#include "robot/hal/hal.h"

namespace fbn::robot::test {

/// A disc standing on the floor that the camera does not see (glass): only a bump finds it.
struct InvisiblePost {
  Eigen::Vector2d centre_W;
  double radius_m = 0.05;
};

/// A motion the fake robot was told to make, with the true pose after it.
struct FakeMotion {
  enum class Kind { kTranslate, kRotate } kind = Kind::kTranslate;
  double amount = 0.0;  ///< metres or radians, as commanded
  nav::Pose2 after_W;
  bool bumped = false;
};

/// A synchronous-drive base with exact odometry and no dynamics: a translation or rotation
/// happens at once in WaitUntilIdle, stopping where the disc of radius_m meets a post (the bump
/// switch nearest that direction closes). Time advances by distance / speed.
class FakeRobot final : public Robot {
 public:
  explicit FakeRobot(double radius_m, std::vector<InvisiblePost> posts = {})
      : radius_m_(radius_m), posts_(std::move(posts)) {}

  HalStatus TranslateRelative(double distance_m) override {
    pending_ = FakeMotion{FakeMotion::Kind::kTranslate, distance_m, {}, false};
    return {};
  }
  HalStatus RotateRelative(double angle_rad) override {
    pending_ = FakeMotion{FakeMotion::Kind::kRotate, angle_rad, {}, false};
    return {};
  }
  HalStatus SetTranslateVelocity(double velocity_mps) override {
    translate_mps_ = velocity_mps;
    return {};
  }
  HalStatus SetRotateVelocity(double velocity_radps) override {
    rotate_radps_ = velocity_radps;
    return {};
  }
  HalStatus Halt() override {
    ++halts_;
    pending_.reset();
    return {};
  }
  MotionResult WaitUntilIdle(double timeout_s) override {
    if (interrupted_) return Interrupted();
    MotionResult result;
    if (pending_) result = Apply(*pending_, timeout_s);
    pending_.reset();
    result.end_time_s = now_s_;
    return result;
  }
  MotionResult Wait(double duration_s) override {
    if (interrupted_) return Interrupted();
    now_s_ += duration_s;
    return {MotionOutcome::kDone, std::nullopt, {}, now_s_};
  }
  nav::Pose2 odometry_pose() const override { return pose_W_; }
  std::uint8_t bump_mask() const override { return 0; }
  bool moving() const override { return pending_.has_value(); }
  RobotHealth health() const override { return {}; }
  HalClock clock() const override { return HalClock::kSimulated; }
  void Interrupt() noexcept override { interrupted_ = true; }

  /// The true pose (the odometry is exact).
  const nav::Pose2& pose_W() const { return pose_W_; }
  double now_s() const { return now_s_; }
  /// Lets frame_period_s pass: a camera frame's exposure.
  void Tick(double frame_period_s) { now_s_ += frame_period_s; }
  const std::vector<FakeMotion>& motions() const { return motions_; }
  int bumps() const {
    return static_cast<int>(std::count_if(motions_.begin(), motions_.end(),
                                          [](const FakeMotion& m) { return m.bumped; }));
  }
  int halts() const { return halts_; }
  /// Translations that started with the disc already touching a post: pushing into it.
  int pushes() const { return pushes_; }

 private:
  static constexpr double kSettle_s = 0.05;  ///< added to every motion's time

  MotionResult Interrupted() {
    interrupted_ = false;
    pending_.reset();
    MotionResult r{MotionOutcome::kFault, std::nullopt, {}, now_s_};
    r.status = {HalError::kInterrupted, "interrupted"};
    return r;
  }

  MotionResult Apply(FakeMotion motion, double timeout_s) {
    MotionResult result;
    double duration_s = kSettle_s;
    if (motion.kind == FakeMotion::Kind::kRotate) {
      pose_W_.yaw_rad += motion.amount;
      duration_s += std::abs(motion.amount) / rotate_radps_;
    } else {
      const double travelled_m = Translate(motion.amount, result);
      motion.bumped = result.outcome == MotionOutcome::kBumped;
      duration_s += std::abs(travelled_m) / translate_mps_;
    }
    if (duration_s > timeout_s) {
      result = MotionResult{MotionOutcome::kTimeout, std::nullopt, {}, 0.0};
      duration_s = timeout_s;
    }
    now_s_ += duration_s;
    if (result.bump) result.bump->time_s = now_s_;
    motion.after_W = pose_W_;
    motions_.push_back(motion);
    return result;
  }

  /// Moves the disc along its heading until it meets a post; returns the distance travelled.
  double Translate(double distance_m, MotionResult& result) {
    const Eigen::Vector2d start(pose_W_.x_m, pose_W_.y_m);
    const Eigen::Vector2d step =
        (distance_m >= 0 ? 1.0 : -1.0) *
        Eigen::Vector2d(std::cos(pose_W_.yaw_rad), std::sin(pose_W_.yaw_rad));
    const double length_m = std::abs(distance_m);
    double stop_m = length_m;
    const InvisiblePost* hit = nullptr;
    for (const InvisiblePost& post : posts_) {
      const double reach = radius_m_ + post.radius_m;
      if ((post.centre_W - start).norm() <= reach + 1e-9) {
        if ((post.centre_W - start).dot(step) > 0.0) {  // pushing into it
          ++pushes_;
          stop_m = 0.0;
          hit = &post;
        }
        continue;
      }
      // |start + s·step − c| = reach, the first s ≥ 0.
      const Eigen::Vector2d d = start - post.centre_W;
      const double b = d.dot(step), c = d.squaredNorm() - reach * reach;
      const double disc = b * b - c;
      if (disc < 0.0) continue;
      const double s = -b - std::sqrt(disc);
      if (s >= 0.0 && s < stop_m) {
        stop_m = s;
        hit = &post;
      }
    }
    const Eigen::Vector2d end = start + stop_m * step;
    pose_W_.x_m = end.x();
    pose_W_.y_m = end.y();
    if (hit != nullptr) {
      const Eigen::Vector2d to_post = hit->centre_W - end;
      const double bearing = std::atan2(to_post.y(), to_post.x()) - pose_W_.yaw_rad;
      const int index = static_cast<int>(std::lround(bearing / nav::kBumpSwitchSpacing_rad)) %
                        nav::kBumpSwitchCount;
      const int switch_index = (index + nav::kBumpSwitchCount) % nav::kBumpSwitchCount;
      result.outcome = MotionOutcome::kBumped;
      result.bump = BumpReport{switch_index, std::string(nav::kBumpSwitchNames[switch_index]), 0.0};
    }
    return (distance_m >= 0 ? 1.0 : -1.0) * stop_m;
  }

  double radius_m_;
  std::vector<InvisiblePost> posts_;
  nav::Pose2 pose_W_;
  double now_s_ = 0.0;
  double translate_mps_ = 0.4;
  double rotate_radps_ = 1.0;
  std::optional<FakeMotion> pending_;
  std::vector<FakeMotion> motions_;
  int halts_ = 0;
  int pushes_ = 0;
  bool interrupted_ = false;
};

/// A camera on `robot` at X_BC that sees an endless flat floor with a seeded random texture
/// (blobs of a few centimetres, grey darkest_grey…brightest_grey, 40…215 unless told), grey 128
/// above the horizon and beyond
/// kFloorRange_m, and Gaussian noise of sigma grey levels. Each grab takes one frame period of
/// the robot's time and is stamped with it. From the stale_from-th grab on (0: never) it hands
/// out the last fresh frame again.
class FloorCamera final : public Camera {
 public:
  FloorCamera(FakeRobot& robot, const nav::PinholeCamera& model, const Eigen::Isometry3d& X_BC,
              std::uint64_t seed, double sigma = 2.0, double darkest_grey = 40.0,
              double brightest_grey = 215.0)
      : robot_(robot), model_(model), X_BC_(X_BC), rng_(seed), sigma_(sigma) {
    cv::Mat noise(kTexture_px, kTexture_px, CV_32FC1);
    rng_.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    cv::GaussianBlur(noise, texture_, cv::Size(), kBlobSigma_px);
    cv::normalize(texture_, texture_, darkest_grey, brightest_grey, cv::NORM_MINMAX);
  }

  void StaleFrom(int grab) { stale_from_ = grab; }
  int grabs() const { return grabs_; }

  GrabResult Grab() override {
    ++grabs_;
    if (stale_from_ > 0 && grabs_ >= stale_from_ && !last_.frame.image.empty()) return last_;
    robot_.Tick(kFramePeriod_s);
    last_.frame = {Render(robot_.pose_W()), robot_.now_s()};
    return last_;
  }
  const nav::PinholeCamera& model() const override { return model_; }
  HalClock clock() const override { return HalClock::kSimulated; }

 private:
  static constexpr int kTexture_px = 3000;
  static constexpr double kTexel_m = 0.004;  ///< the texture spans ±6 m around W's origin
  static constexpr double kBlobSigma_px = 2.5;
  static constexpr double kFloorRange_m = 8.0;
  static constexpr double kFramePeriod_s = 1.0 / 30.0;
  static constexpr float kSkyGrey = 128.0f;

  cv::Mat Render(const nav::Pose2& pose_W) {
    const Eigen::Isometry3d X_WC = nav::RobotInWorld(pose_W) * X_BC_;
    const nav::FloorPlane floor_C = nav::FloorPlane::FromCameraPose(X_WC);
    cv::Mat map_x(model_.height_px(), model_.width_px(), CV_32FC1, cv::Scalar(-1.0f));
    cv::Mat map_y = map_x.clone();
    for (int l = 0; l < map_x.rows; ++l) {
      for (int k = 0; k < map_x.cols; ++k) {
        const Eigen::Vector3d p = model_.Normalized(k, l);
        const double z = floor_C.Depth(p);
        if (z == nav::kInvalidDepth_m || z <= 0.0 || (z * p).norm() > kFloorRange_m) continue;
        const Eigen::Vector3d q_W = X_WC * (z * p);
        map_x.at<float>(l, k) = static_cast<float>(q_W.x() / kTexel_m + kTexture_px / 2.0);
        map_y.at<float>(l, k) = static_cast<float>(kTexture_px / 2.0 - q_W.y() / kTexel_m);
      }
    }
    cv::Mat seen;
    cv::remap(texture_, seen, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar(kSkyGrey));
    cv::Mat noise(seen.size(), CV_32FC1);
    rng_.fill(noise, cv::RNG::NORMAL, 0.0, sigma_);
    cv::Mat image;
    cv::Mat noisy = seen + noise;
    noisy.convertTo(image, CV_8UC1);
    return image;
  }

  FakeRobot& robot_;
  nav::PinholeCamera model_;
  Eigen::Isometry3d X_BC_;
  cv::RNG rng_;
  double sigma_;
  cv::Mat texture_;
  int stale_from_ = 0;
  int grabs_ = 0;
  GrabResult last_;
};

}  // namespace fbn::robot::test
