#pragma once
/// @file
/// What the fbn program writes for a rendered frame and a pair (docs/cli.md lists the files).

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "robot/output/output_dir.h"
#include "robot/session/files.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace fbn::robot {

/// Everything known about one frame besides its pixels.
struct FrameInfo {
  sim::Pose2 ground_truth_W;
  sim::Pose2 odometry_W;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  double time_s = 0.0;
  std::uint64_t noise_seed = 0;
};

/// Writes a frame into `folder` (relative, inside `out`; "" for its top): image.png (8-bit),
/// depth_mm.png (16-bit millimetres, 0 = no return), depth_m.tiff (32-bit float metres, 0 = no
/// return), labels.png (8-bit label values), labels_color.png (for people), pose.json (camera
/// model, X_WC, X_WB, poses, time, seed).
void WriteFrame(const OutputDir& out, const std::filesystem::path& folder,
                const sim::RenderedFrame& frame, const nav::PinholeCamera& camera,
                const FrameInfo& info);

}  // namespace fbn::robot
