#include "robot/sim_backend/sim_backend.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <optional>
#include <string>

#include "sim/renderer.h"

namespace fbn::robot {
namespace {

/// Simulated time allowed for the axes to come to rest after a halt.
constexpr double kHaltSettle_s = 5.0;

HalStatus BadArgument(const std::string& what) { return {HalError::kDevice, what}; }

class SimRobot final : public Robot {
 public:
  explicit SimRobot(sim::World& world) : world_(world) {}

  HalStatus TranslateRelative(double distance_m) override {
    if (!std::isfinite(distance_m)) return BadArgument("translate distance is not finite");
    world_.TranslateRelative(distance_m);
    return {};
  }
  HalStatus RotateRelative(double angle_rad) override {
    if (!std::isfinite(angle_rad)) return BadArgument("rotate angle is not finite");
    world_.RotateRelative(angle_rad);
    return {};
  }
  HalStatus SetTranslateVelocity(double velocity_mps) override {
    if (!std::isfinite(velocity_mps)) return BadArgument("translate velocity is not finite");
    world_.SetTranslateVelocity(velocity_mps);
    return {};
  }
  HalStatus SetRotateVelocity(double velocity_radps) override {
    if (!std::isfinite(velocity_radps)) return BadArgument("rotate velocity is not finite");
    world_.SetRotateVelocity(velocity_radps);
    return {};
  }
  HalStatus Halt() override {
    world_.Halt();
    return {};
  }
  MotionResult WaitUntilIdle(double timeout_s) override {
    if (interrupted_.exchange(false)) return Interrupted();
    const sim::RunResult run = world_.RunUntilIdle(timeout_s);
    MotionResult result;
    switch (run.outcome) {
      case sim::RunOutcome::kDone:
        result.outcome = MotionOutcome::kDone;
        break;
      case sim::RunOutcome::kBumped:
        result.outcome = MotionOutcome::kBumped;
        result.bump = BumpReport{run.bump->switch_index, std::string(run.bump->switch_name),
                                 run.bump->time_s};
        break;
      case sim::RunOutcome::kTimeout:
        result.outcome = MotionOutcome::kTimeout;
        world_.Halt();
        world_.RunUntilIdle(kHaltSettle_s);
        break;
    }
    result.end_time_s = world_.time_s();
    return result;
  }
  MotionResult Wait(double duration_s) override {
    if (interrupted_.exchange(false)) return Interrupted();
    MotionResult result;
    if (!std::isfinite(duration_s)) {
      result.outcome = MotionOutcome::kFault;
      result.status = BadArgument("wait duration is not finite");
      return result;
    }
    const double end_s = world_.time_s() + std::max(0.0, duration_s);
    while (world_.time_s() + 0.5 * world_.step_s() < end_s) {
      if (const std::optional<sim::BumpEvent> bump = world_.Step()) {
        result.outcome = MotionOutcome::kBumped;
        result.bump = BumpReport{bump->switch_index, std::string(bump->switch_name), bump->time_s};
        break;
      }
    }
    result.end_time_s = world_.time_s();
    return result;
  }
  nav::Pose2 odometry_pose() const override { return world_.odometry_pose(); }
  std::uint8_t bump_mask() const override { return world_.bump_mask(); }
  bool moving() const override { return !world_.idle(); }
  RobotHealth health() const override { return {true, "simulated B12"}; }
  HalClock clock() const override { return HalClock::kSimulated; }
  // A simulated wait takes milliseconds of wall time: the flag is read as the next one starts.
  void Interrupt() noexcept override { interrupted_.store(true); }

 private:
  MotionResult Interrupted() {
    world_.Halt();
    world_.RunUntilIdle(kHaltSettle_s);
    MotionResult result;
    result.outcome = MotionOutcome::kFault;
    result.status = {HalError::kInterrupted, "interrupted: the simulated base was halted"};
    result.end_time_s = world_.time_s();
    return result;
  }

  sim::World& world_;
  std::atomic<bool> interrupted_{false};
};

class SimCamera final : public Camera {
 public:
  SimCamera(const sim::World& world, sim::Renderer& renderer, sim::RenderedFrame& last)
      : world_(world), renderer_(renderer), last_(last) {}

  GrabResult Grab() override {
    last_ = sim::RenderFromRobot(renderer_, world_.scene(), world_.ground_truth_pose(),
                                 world_.obstacle_poses_W(), frame_index_++);
    GrabResult result;
    result.frame.image = last_.image;
    result.frame.timestamp_s = world_.time_s();
    return result;
  }
  const nav::PinholeCamera& model() const override { return renderer_.camera(); }
  HalClock clock() const override { return HalClock::kSimulated; }

 private:
  const sim::World& world_;
  sim::Renderer& renderer_;
  sim::RenderedFrame& last_;
  std::uint64_t frame_index_ = 0;
};

}  // namespace

struct SimBackend::Impl {
  explicit Impl(const sim::Scene& scene)
      : world(scene), renderer(scene), robot(world), camera(world, renderer, last_frame) {}
  sim::World world;
  sim::Renderer renderer;
  sim::RenderedFrame last_frame;
  SimRobot robot;
  SimCamera camera;
};

SimBackend::SimBackend(const sim::Scene& scene) : impl_(std::make_unique<Impl>(scene)) {}
SimBackend::~SimBackend() = default;
Robot& SimBackend::robot() { return impl_->robot; }
Camera& SimBackend::camera() { return impl_->camera; }
sim::World& SimBackend::world() { return impl_->world; }
const sim::World& SimBackend::world() const { return impl_->world; }
const sim::RenderedFrame& SimBackend::last_frame() const { return impl_->last_frame; }

}  // namespace fbn::robot
