#pragma once
/// @file
/// The emulated base's camera, for hardware in the loop: the emulator's world rendered from the
/// base's ground-truth pose through the scene's camera block, as the camera riding on a real B12
/// would see it. Served by fbn b12-emulator --camera-bind (docs/real-robot.md).
///
/// Frames are stamped with the system clock when rendered (HalClock::kSystem), as a real camera's
/// frames are, so that the navigator compares them with the B12 driver's motion ends. Frame n
/// carries the scene's sensor noise seeded with sim::FrameNoiseSeed(noise.seed, n). One thread
/// grabs (the renderer's OSMesa context is its own); the emulator's loop may run on another.

#include <cstdint>
#include <memory>

#include "robot/b12_emulator/b12_emulator.h"
#include "robot/hal/hal.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace fbn::robot {

class EmulatedCamera final : public Camera {
 public:
  /// `emulator` must outlive the camera. Throws std::invalid_argument for a scene the renderer
  /// rejects.
  EmulatedCamera(B12Emulator& emulator, const sim::Scene& scene);

  GrabResult Grab() override;
  const nav::PinholeCamera& model() const override;
  HalClock clock() const override { return HalClock::kSystem; }

 private:
  B12Emulator& emulator_;
  sim::Scene scene_;
  sim::Renderer renderer_;
  std::uint64_t frame_index_ = 0;
};

}  // namespace fbn::robot
