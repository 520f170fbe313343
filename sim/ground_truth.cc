#include "sim/ground_truth.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/floor_plane.h"

namespace fbn::sim {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kMillimetresPerMetre = 1000.0;

void RequireType(const cv::Mat& m, int type, const char* what, const char* fn) {
  if (m.empty() || m.type() != type) {
    throw std::invalid_argument(std::string(fn) + ": " + what + " has the wrong type or is empty");
  }
}

void RequireSize(const cv::Mat& m, const nav::PinholeCamera& camera, const char* what,
                 const char* fn) {
  if (m.cols != camera.width_px() || m.rows != camera.height_px()) {
    throw std::invalid_argument(std::string(fn) + ": " + what + " is " + std::to_string(m.cols) +
                                "x" + std::to_string(m.rows) + ", camera is " +
                                std::to_string(camera.width_px()) + "x" +
                                std::to_string(camera.height_px()));
  }
}

}  // namespace

cv::Mat FlowFromDepth(const cv::Mat& depth1_m, const nav::PinholeCamera& camera,
                      const Eigen::Isometry3d& X_WC1, const Eigen::Isometry3d& X_WC2) {
  RequireType(depth1_m, CV_32FC1, "depth1_m", "FlowFromDepth");
  RequireSize(depth1_m, camera, "depth1_m", "FlowFromDepth");
  const Eigen::Isometry3d X_C2C1 = X_WC2.inverse() * X_WC1;
  cv::Mat flow(depth1_m.size(), CV_32FC2, cv::Scalar(kNaN, kNaN));
  for (int l = 0; l < depth1_m.rows; ++l) {
    const float* depth_row = depth1_m.ptr<float>(l);
    cv::Vec2f* flow_row = flow.ptr<cv::Vec2f>(l);
    for (int k = 0; k < depth1_m.cols; ++k) {
      const double z = depth_row[k];
      if (z == nav::kInvalidDepth_m || !std::isfinite(z)) continue;
      const Eigen::Vector3d p_C2 = X_C2C1 * (z * camera.Normalized(k, l));
      if (!(p_C2.z() > 0.0)) continue;
      const Eigen::Vector2d pixel2 = camera.Project(p_C2);
      flow_row[k] =
          cv::Vec2f(static_cast<float>(pixel2.x() - k), static_cast<float>(pixel2.y() - l));
    }
  }
  return flow;
}

cv::Mat OcclusionMask(const cv::Mat& flow, const cv::Mat& depth1_m, const cv::Mat& depth2_m,
                      const nav::PinholeCamera& camera, const Eigen::Isometry3d& X_WC1,
                      const Eigen::Isometry3d& X_WC2, double rel_tol) {
  RequireType(flow, CV_32FC2, "flow", "OcclusionMask");
  RequireType(depth1_m, CV_32FC1, "depth1_m", "OcclusionMask");
  RequireType(depth2_m, CV_32FC1, "depth2_m", "OcclusionMask");
  RequireSize(flow, camera, "flow", "OcclusionMask");
  RequireSize(depth1_m, camera, "depth1_m", "OcclusionMask");
  RequireSize(depth2_m, camera, "depth2_m", "OcclusionMask");
  const Eigen::Isometry3d X_C2C1 = X_WC2.inverse() * X_WC1;
  const int w = camera.width_px();
  const int h = camera.height_px();
  cv::Mat mask(flow.size(), CV_8UC1, cv::Scalar(kOccluded));
  for (int l = 0; l < h; ++l) {
    const cv::Vec2f* flow_row = flow.ptr<cv::Vec2f>(l);
    const float* depth_row = depth1_m.ptr<float>(l);
    unsigned char* mask_row = mask.ptr<unsigned char>(l);
    for (int k = 0; k < w; ++k) {
      const double u = flow_row[k][0];
      const double v = flow_row[k][1];
      const double z1 = depth_row[k];
      if (!std::isfinite(u) || !std::isfinite(v) || z1 == nav::kInvalidDepth_m) continue;
      const double k2 = k + u;
      const double l2 = l + v;
      if (!(k2 >= 0.0 && k2 <= w - 1 && l2 >= 0.0 && l2 <= h - 1)) continue;
      const double z2 = (X_C2C1 * (z1 * camera.Normalized(k, l))).z();
      const int k0 = std::min(static_cast<int>(k2), w - 2);
      const int l0 = std::min(static_cast<int>(l2), h - 2);
      const double a = k2 - k0;
      const double b = l2 - l0;
      const float d00 = depth2_m.at<float>(l0, k0);
      const float d01 = depth2_m.at<float>(l0, k0 + 1);
      const float d10 = depth2_m.at<float>(l0 + 1, k0);
      const float d11 = depth2_m.at<float>(l0 + 1, k0 + 1);
      if (d00 == nav::kInvalidDepth_m || d01 == nav::kInvalidDepth_m ||
          d10 == nav::kInvalidDepth_m || d11 == nav::kInvalidDepth_m) {
        continue;
      }
      const double inv_z =
          (1.0 - b) * ((1.0 - a) / d00 + a / d01) + b * ((1.0 - a) / d10 + a / d11);
      if (std::abs(1.0 / inv_z - z2) <= rel_tol * z2) mask_row[k] = kVisible;
    }
  }
  return mask;
}

cv::Mat WarpByFlow(const cv::Mat& image2, const cv::Mat& flow) {
  RequireType(flow, CV_32FC2, "flow", "WarpByFlow");
  if (image2.channels() != 1 || image2.size() != flow.size()) {
    throw std::invalid_argument("WarpByFlow: image2 must be single-channel and the flow's size");
  }
  cv::Mat image2_f;
  image2.convertTo(image2_f, CV_32F);
  cv::Mat map(flow.size(), CV_32FC2);
  cv::Mat unknown(flow.size(), CV_8UC1, cv::Scalar(0));
  const float k_max = static_cast<float>(flow.cols - 1);
  const float l_max = static_cast<float>(flow.rows - 1);
  for (int l = 0; l < flow.rows; ++l) {
    const cv::Vec2f* flow_row = flow.ptr<cv::Vec2f>(l);
    cv::Vec2f* map_row = map.ptr<cv::Vec2f>(l);
    std::uint8_t* unknown_row = unknown.ptr<std::uint8_t>(l);
    for (int k = 0; k < flow.cols; ++k) {
      const cv::Vec2f f = flow_row[k];
      const float k2 = static_cast<float>(k) + f[0];
      const float l2 = static_cast<float>(l) + f[1];
      // NaN fails every comparison, so unknown flow lands here too.
      const bool inside = k2 >= 0.0f && k2 <= k_max && l2 >= 0.0f && l2 <= l_max;
      map_row[k] = inside ? cv::Vec2f(k2, l2) : cv::Vec2f(0.0f, 0.0f);
      unknown_row[k] = inside ? 0 : 1;
    }
  }
  // Replicated borders only feed zero-weight taps on the last row and column.
  cv::Mat warped;
  cv::remap(image2_f, warped, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  warped.setTo(cv::Scalar(kNaN), unknown);
  return warped;
}

cv::Mat DepthToMillimetres(const cv::Mat& depth_m) {
  RequireType(depth_m, CV_32FC1, "depth_m", "DepthToMillimetres");
  cv::Mat mm(depth_m.size(), CV_16UC1);
  for (int l = 0; l < depth_m.rows; ++l) {
    const float* in = depth_m.ptr<float>(l);
    std::uint16_t* out = mm.ptr<std::uint16_t>(l);
    for (int k = 0; k < depth_m.cols; ++k) {
      const double value_mm = std::round(static_cast<double>(in[k]) * kMillimetresPerMetre);
      const bool valid = in[k] != nav::kInvalidDepth_m && std::isfinite(in[k]) && value_mm > 0.0 &&
                         value_mm <= kMaxPngDepth_m * kMillimetresPerMetre;
      out[k] = valid ? static_cast<std::uint16_t>(value_mm) : 0;
    }
  }
  return mm;
}

cv::Mat DepthFromMillimetres(const cv::Mat& depth_mm) {
  RequireType(depth_mm, CV_16UC1, "depth_mm", "DepthFromMillimetres");
  cv::Mat depth_m;
  depth_mm.convertTo(depth_m, CV_32F, 1.0 / kMillimetresPerMetre);
  return depth_m;  // 0 mm → 0 m = kInvalidDepth_m
}

void WriteDepthPng(const std::filesystem::path& path, const cv::Mat& depth_m) {
  if (!cv::imwrite(path.string(), DepthToMillimetres(depth_m))) {
    throw std::runtime_error("WriteDepthPng: cannot write " + path.string());
  }
}

cv::Mat ReadDepthPng(const std::filesystem::path& path) {
  const cv::Mat mm = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (mm.empty()) throw std::runtime_error("ReadDepthPng: cannot read " + path.string());
  if (mm.type() != CV_16UC1) {
    throw std::runtime_error("ReadDepthPng: " + path.string() +
                             " is not a 16-bit single-channel PNG");
  }
  return DepthFromMillimetres(mm);
}

}  // namespace fbn::sim
