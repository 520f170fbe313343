#include "robot/b12_emulator/emulated_camera.h"

#include <vector>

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
  result.frame.image =
      sim::RenderFromRobot(renderer_, scene_, pose_W, obstacles_W, frame_index_++).image;
  return result;
}

const nav::PinholeCamera& EmulatedCamera::model() const { return renderer_.camera(); }

}  // namespace fbn::robot
