#pragma once
/// @file
/// The simulator behind the HAL: a sim::World (Bullet, the B12) and a sim::Renderer (OSMesa,
/// the WAT-902A) built from one scene, exposed as a Robot and a Camera.
///
/// Simulated time advances only inside Robot::WaitUntilIdle; Camera::Grab renders the world as
/// it is at that moment, from the camera's ground-truth pose, with the scene's sensor noise
/// (frame n seeded with FrameNoiseSeed(noise.seed, n)). Ground truth stays reachable through
/// world() for metrics and tests; the navigation loop must not use it.

#include <cstdint>
#include <memory>

#include "robot/hal/hal.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/world.h"

namespace fbn::robot {

class SimBackend {
 public:
  /// Builds the world and the renderer (about half a second: an OSMesa context and the floor
  /// texture). Throws std::invalid_argument for a scene the world or renderer rejects.
  explicit SimBackend(const sim::Scene& scene);
  ~SimBackend();
  SimBackend(const SimBackend&) = delete;
  SimBackend& operator=(const SimBackend&) = delete;

  Robot& robot();
  Camera& camera();

  /// Ground truth, for measuring a run (never for navigating it).
  sim::World& world();
  const sim::World& world() const;
  /// The frame most recently grabbed, with its depth, labels and X_WC.
  const sim::RenderedFrame& last_frame() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot
