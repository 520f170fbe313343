#include "robot/b12_emulator/emulated_camera.h"

#include <vector>

#include "sim/camera_mount.h"

namespace fbn::robot {

EmulatedCamera::EmulatedCamera(B12Emulator& emulator, const sim::Scene& scene)
    : emulator_(emulator), scene_(scene), renderer_(scene) {}

GrabResult EmulatedCamera::Grab() {
  // Stamped before the world is read: the pose rendered is never older than the stamp says.
  GrabResult result;
  result.frame.timestamp_s = SystemClockNow_s();
  sim::Pose2 pose_W;
  std::vector<Eigen::Isometry3d> obstacles_W;
  emulator_.WithWorld([&](sim::World& world) {
    pose_W = world.ground_truth_pose();
    obstacles_W = world.obstacle_poses_W();
  });
  const std::uint64_t seed = sim::FrameNoiseSeed(scene_.noise.seed, frame_index_++);
  result.frame.image =
      renderer_.Render(sim::CameraInWorld(pose_W, scene_.camera), obstacles_W, seed).image;
  return result;
}

const nav::PinholeCamera& EmulatedCamera::model() const { return renderer_.camera(); }

}  // namespace fbn::robot
