#include "robot/session/files.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

namespace fbn::robot {

nlohmann::json PoseJson(const Eigen::Isometry3d& X_AB) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    rows.push_back(
        {X_AB.matrix()(r, 0), X_AB.matrix()(r, 1), X_AB.matrix()(r, 2), X_AB.matrix()(r, 3)});
  }
  const Eigen::Matrix3d R = X_AB.linear();
  // Z-Y-X (yaw, pitch, roll) Euler angles.
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const Eigen::Vector3d t = X_AB.translation();
  return {
      {"matrix", rows}, {"translation_m", {t.x(), t.y(), t.z()}}, {"rpy_rad", {roll, pitch, yaw}}};
}

nlohmann::json Pose2Json(const nav::Pose2& pose) {
  return {{"x_m", pose.x_m}, {"y_m", pose.y_m}, {"yaw_rad", pose.yaw_rad}};
}

nlohmann::json CameraJson(const nav::PinholeCamera& camera) {
  return {{"width_px", camera.width_px()},     {"height_px", camera.height_px()},
          {"alpha_x_px", camera.alpha_x_px()}, {"alpha_y_px", camera.alpha_y_px()},
          {"c_x_px", camera.c_x_px()},         {"c_y_px", camera.c_y_px()},
          {"hfov_rad", camera.hfov_rad()},     {"vfov_rad", camera.vfov_rad()}};
}

std::string EncodeImage(const std::filesystem::path& name, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(name.extension().string(), image, bytes);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(name.string() + ": image encoding failed: " + e.what());
  }
  if (!ok) throw std::runtime_error(name.string() + ": image encoding failed");
  return {bytes.begin(), bytes.end()};
}

void WriteImage(const OutputDir& out, const std::filesystem::path& relative, const cv::Mat& image) {
  out.Write(relative, EncodeImage(relative, image));
}

void WriteJson(const OutputDir& out, const std::filesystem::path& relative,
               const nlohmann::json& json) {
  out.Write(relative, json.dump(2) + "\n");
}

void WriteText(const OutputDir& out, const std::filesystem::path& relative, std::string_view text) {
  out.Write(relative, text);
}

}  // namespace fbn::robot
