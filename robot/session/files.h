#pragma once
/// @file
/// Output files any run writes, simulated or not: images, JSON and text through an OutputDir, and
/// the JSON forms of poses and camera models (docs/cli.md lists the files).

#include <filesystem>
#include <string>
#include <string_view>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "nav/calibration.h"
#include "nav/pose2.h"
#include "robot/output/output_dir.h"

namespace fbn::robot {

/// {"matrix": 4×4 row-major, "translation_m": [x, y, z], "rpy_rad": [roll, pitch, yaw]}.
nlohmann::json PoseJson(const Eigen::Isometry3d& X_AB);
nlohmann::json Pose2Json(const nav::Pose2& pose);  ///< {"x_m", "y_m", "yaw_rad"}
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

}  // namespace fbn::robot
