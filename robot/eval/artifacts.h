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
#include "sim/renderer.h"
#include "sim/scene.h"

namespace fbn::robot {

/// {"matrix": 4×4 row-major, "translation_m": [x, y, z], "rpy_rad": [roll, pitch, yaw]}.
nlohmann::json PoseJson(const Eigen::Isometry3d& X_AB);
nlohmann::json Pose2Json(const sim::Pose2& pose);
nlohmann::json CameraJson(const nav::PinholeCamera& camera);

/// The bytes of `image` in the format named by the extension of `name` (cv::imencode: .png,
/// .tiff, ...). Throws std::runtime_error naming `name` if OpenCV cannot encode it.
std::string EncodeImage(const std::filesystem::path& name, const cv::Mat& image);

/// Write through `out` (robot/output/output_dir.h: every write checked, OutputError on failure) to
/// the path `relative` inside it: an image encoded by its extension, JSON (2-space indent, trailing
/// newline), text as it is.
void WriteImage(const OutputDir& out, const std::filesystem::path& relative, const cv::Mat& image);
void WriteJson(const OutputDir& out, const std::filesystem::path& relative,
               const nlohmann::json& json);
void WriteText(const OutputDir& out, const std::filesystem::path& relative, std::string_view text);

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
