#include "robot/cli/sim_follow_camera.h"

#include <string>

namespace fbn::robot {

SimFollowCamera::SimFollowCamera(const sim::Scene& scene, const remote::Endpoint& robot_server)
    : scene_(scene), renderer_(scene), truth_(robot_server) {}

GrabResult SimFollowCamera::Grab() {
  const remote::SimTruthResult r = truth_.Query();
  if (!r.status.ok()) return {r.status, {}};
  if (r.truth.obstacles_W.size() != scene_.obstacles.size()) {
    return {
        {HalError::kDevice, truth_.endpoint().ToString() + " simulates " +
                                std::to_string(r.truth.obstacles_W.size()) + " obstacles, scene " +
                                scene_.name + " has " + std::to_string(scene_.obstacles.size()) +
                                ": the robot server runs another scene"},
        {}};
  }
  GrabResult result;
  result.frame.timestamp_s = r.truth.time_s;
  result.frame.image =
      sim::RenderFromRobot(renderer_, scene_, r.truth.pose_W, r.truth.obstacles_W, frame_index_++)
          .image;
  return result;
}

}  // namespace fbn::robot
