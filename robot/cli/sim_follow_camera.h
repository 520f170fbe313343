#pragma once
/// @file
/// A simulated camera riding on a simulated base served in another process: fbn camera-server
/// --camera sim:SCENE --follow tcp://ROBOT_SERVER. Before each frame it asks that robot server
/// for its base's ground truth (remote::SimTruthClient: the base's pose, the simulated time, the
/// obstacles' poses) and renders the scene from there through the scene's camera block — the
/// simulation's counterpart of a camera bolted to the robot. Frames are stamped with the robot
/// server's simulated time (HalClock::kSimulated), so they compare with its motions' ends. Frame
/// n carries the scene's sensor noise seeded with sim::FrameNoiseSeed(noise.seed, n).

#include <cstdint>

#include "robot/hal/hal.h"
#include "robot/remote/endpoint.h"
#include "robot/remote/sim_truth_client.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace fbn::robot {

class SimFollowCamera final : public Camera {
 public:
  /// Throws std::invalid_argument for a scene the renderer rejects. Does not connect yet.
  SimFollowCamera(const sim::Scene& scene, const remote::Endpoint& robot_server);

  /// kDisconnected / kProtocol naming the robot server when its truth does not come; kDevice
  /// when it simulates another scene (a different number of obstacles) or no simulator.
  GrabResult Grab() override;
  const nav::PinholeCamera& model() const override { return renderer_.camera(); }
  HalClock clock() const override { return HalClock::kSimulated; }

 private:
  sim::Scene scene_;
  sim::Renderer renderer_;
  remote::SimTruthClient truth_;
  std::uint64_t frame_index_ = 0;
};

}  // namespace fbn::robot
