#pragma once
/// @file
/// What the fbn program writes for a rendered frame and a pair (docs/cli.md lists the files).

#include <cstdint>
#include <filesystem>
#include <string>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace fbn::robot {

/// The sensor-noise seed of frame `frame_index` of a run seeded with `scene_seed`: a SplitMix64
/// mix, so neighbouring frames get unrelated noise and the same run gets the same bytes.
std::uint64_t FrameNoiseSeed(std::uint64_t scene_seed, std::uint64_t frame_index);

/// {"matrix": 4×4 row-major, "translation_m": [x, y, z], "rpy_rad": [roll, pitch, yaw]}.
nlohmann::json PoseJson(const Eigen::Isometry3d& X_AB);
nlohmann::json Pose2Json(const sim::Pose2& pose);
nlohmann::json CameraJson(const nav::PinholeCamera& camera);

/// Writes an image with cv::imwrite; throws std::runtime_error naming the path on failure.
void WriteImage(const std::filesystem::path& path, const cv::Mat& image);
/// Writes JSON (2-space indent, trailing newline); throws std::runtime_error on failure.
void WriteJson(const std::filesystem::path& path, const nlohmann::json& json);

/// Everything known about one frame besides its pixels.
struct FrameInfo {
  sim::Pose2 ground_truth_W;
  sim::Pose2 odometry_W;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  double time_s = 0.0;
  std::uint64_t noise_seed = 0;
};

/// Writes a frame into `folder`: image.png (8-bit), depth_mm.png (16-bit millimetres, 0 = no
/// return), depth_m.tiff (32-bit float metres, 0 = no return), labels.png (8-bit label values),
/// labels_color.png (for people), pose.json (camera model, X_WC, X_WB, poses, time, seed).
void WriteFrame(const std::filesystem::path& folder, const sim::RenderedFrame& frame,
                const nav::PinholeCamera& camera, const FrameInfo& info);

}  // namespace fbn::robot
