#pragma once
/// @file
/// Rendered pairs for the obstacle-stage scene tests: the paper's 5 cm sideways move (as
/// tests/sim/flow_scene_test.cc makes it), the ground truth of view 1, and depth estimated by
/// our flow with the floor prior (eq. 2.4, ground-truth motion as in the flow tests).

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "nav/depth.h"
#include "nav/floor_layer_check.h"
#include "nav/floor_plane.h"
#include "nav/flow_prior.h"
#include "nav/lk_hs_flow.h"
#include "sim/camera_mount.h"
#include "sim/motion_script.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/world.h"

namespace fbn::sim::test {

inline constexpr char kSidewaysMotion[] = "rotate -90deg; translate 0.05; rotate 90deg";

struct ObstaclePair {
  Scene scene;
  nav::PinholeCamera camera = nav::PinholeCamera::Wat902a();
  RenderedFrame before, after;
  Eigen::Isometry3d X_C2C1;  ///< ground-truth motion of the camera between the views
  cv::Mat prior;             ///< the floor-prior flow under the odometry's motion
  cv::Mat estimated_flow;    ///< our flow as the navigator runs it
  nav::DepthMap estimated;   ///< from estimated_flow with the ground-truth motion

  /// The floor seen from view 1.
  nav::FloorPlane floor() const { return nav::FloorPlane::FromCameraPose(before.X_WC); }
};

/// Our flow (with the given options; by default those the navigator runs) on the pair.
inline cv::Mat EstimateFlow(const ObstaclePair& pair, const nav::LkHsFlowOptions& options =
                                                          nav::LkHsFlowOptions::ForNavigation()) {
  nav::LkHsFlow flow(options);
  return flow.Compute(pair.before.image, pair.after.image, &pair.prior);
}

/// The obstacle map stage 4 makes of the estimated depth and the pair (ObstacleMapFromPair: the
/// basic map, its check against the images, the fillings), with the ground-truth motion.
inline cv::Mat EstimatedObstacleMap(const ObstaclePair& pair,
                                    const nav::ObstacleMapOptions& options = {},
                                    const nav::FloorLayerCheckOptions& layer = {}) {
  nav::PairEvidence evidence{
      pair.before.image, pair.after.image, pair.estimated_flow, {}, pair.X_C2C1};
  const nav::DepthOptions depth;
  nav::TextureEigenvalue(pair.before.image, depth.texture_window_sigma_px,
                         depth.texture_presmoothing_sigma_px, &evidence.larger_eigenvalue);
  return nav::ObstacleMapFromPair(pair.estimated.depth_m, pair.camera, pair.floor(), evidence,
                                  options, layer);
}

/// Renders the sideways pair of a scene from its start pose.
inline ObstaclePair RenderSidewaysPair(const Scene& scene) {
  ObstaclePair pair;
  pair.scene = scene;
  Renderer renderer(scene);
  World world(scene);
  pair.camera = renderer.camera();
  const Eigen::Isometry3d X_WC1_odometry = CameraInWorld(world.odometry_pose(), scene.camera);
  pair.before = renderer.Render(CameraInWorld(world.ground_truth_pose(), scene.camera), {}, 1);
  RunMotionScript(world, ParseMotionScript(kSidewaysMotion));
  pair.after = renderer.Render(CameraInWorld(world.ground_truth_pose(), scene.camera), {}, 2);
  const Eigen::Isometry3d X_WC2_odometry = CameraInWorld(world.odometry_pose(), scene.camera);
  pair.X_C2C1 = pair.after.X_WC.inverse() * pair.before.X_WC;
  pair.prior = nav::FloorPriorFlow(pair.camera, nav::FloorPlane::FromCameraPose(X_WC1_odometry),
                                   X_WC2_odometry.inverse() * X_WC1_odometry);
  pair.estimated_flow = EstimateFlow(pair);
  pair.estimated =
      nav::DepthFromFlow(pair.estimated_flow, pair.before.image, pair.camera, pair.X_C2C1);
  return pair;
}

/// The scene file scenes/<name>.yaml.
inline Scene LibraryScene(const std::string& name) {
  return LoadScene(std::string(FBN_SOURCE_DIR "/scenes/") + name + ".yaml");
}

/// Writes a map (CV_32FC1 in [0, 1], NaN unknown) as a PNG — grey 0 floor … 255 obstacle, blue
/// unknown — when FBN_OBSTACLE_PNG_DIR names a directory; for looking at, not for asserting.
inline void MaybeWriteMapPng(const cv::Mat& map, const std::string& name) {
  const char* dir = std::getenv("FBN_OBSTACLE_PNG_DIR");
  if (dir == nullptr) return;
  cv::Mat out(map.size(), CV_8UC3);
  for (int l = 0; l < map.rows; ++l) {
    for (int k = 0; k < map.cols; ++k) {
      const float v = map.at<float>(l, k);
      out.at<cv::Vec3b>(l, k) =
          std::isnan(v) ? cv::Vec3b(255, 0, 0)
                        : cv::Vec3b::all(static_cast<unsigned char>(std::lround(255.0 * v)));
    }
  }
  cv::imwrite((std::filesystem::path(dir) / (name + ".png")).string(), out);
}

/// Writes a BGR picture when FBN_OBSTACLE_PNG_DIR names a directory.
inline void MaybeWritePng(const cv::Mat& bgr, const std::string& name) {
  const char* dir = std::getenv("FBN_OBSTACLE_PNG_DIR");
  if (dir == nullptr) return;
  cv::imwrite((std::filesystem::path(dir) / (name + ".png")).string(), bgr);
}

}  // namespace fbn::sim::test
