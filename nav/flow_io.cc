#include "nav/flow_io.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace fbn::nav {
namespace {

constexpr float kFloTag = 202021.25f;
constexpr std::int32_t kMaxFloSide = 1 << 15;

}  // namespace

void WriteFlo(const std::filesystem::path& path, const cv::Mat& flow) {
  if (flow.type() != CV_32FC2 || flow.empty()) {
    throw std::invalid_argument("WriteFlo: flow must be a non-empty CV_32FC2 Mat");
  }
  const std::filesystem::path tmp = path.string() + ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path.string() + ": cannot open for writing");
    const std::int32_t w = flow.cols;
    const std::int32_t h = flow.rows;
    out.write(reinterpret_cast<const char*>(&kFloTag), sizeof kFloTag);
    out.write(reinterpret_cast<const char*>(&w), sizeof w);
    out.write(reinterpret_cast<const char*>(&h), sizeof h);
    std::vector<float> row(2 * static_cast<std::size_t>(w));
    for (int l = 0; l < h; ++l) {
      const float* src = flow.ptr<float>(l);
      for (int i = 0; i < 2 * w; ++i) row[i] = std::isfinite(src[i]) ? src[i] : kFloUnknown;
      out.write(reinterpret_cast<const char*>(row.data()),
                static_cast<std::streamsize>(row.size() * sizeof(float)));
    }
    if (!out) {
      std::filesystem::remove(tmp);
      throw std::runtime_error(path.string() + ": write failed");
    }
  }
  std::filesystem::rename(tmp, path);
}

cv::Mat ReadFlo(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open (missing or unreadable)");
  float tag = 0.0f;
  std::int32_t w = 0;
  std::int32_t h = 0;
  in.read(reinterpret_cast<char*>(&tag), sizeof tag);
  in.read(reinterpret_cast<char*>(&w), sizeof w);
  in.read(reinterpret_cast<char*>(&h), sizeof h);
  if (!in) throw std::runtime_error(path.string() + ": too short for a .flo header (12 bytes)");
  if (tag != kFloTag) {
    throw std::runtime_error(path.string() + ": not a Middlebury .flo file (tag " +
                             std::to_string(tag) + ", expected 202021.25)");
  }
  if (w <= 0 || h <= 0 || w > kMaxFloSide || h > kMaxFloSide) {
    throw std::runtime_error(path.string() + ": bad .flo size " + std::to_string(w) + "x" +
                             std::to_string(h));
  }
  cv::Mat flow(h, w, CV_32FC2);
  for (int l = 0; l < h; ++l) {
    float* dst = flow.ptr<float>(l);
    in.read(reinterpret_cast<char*>(dst), static_cast<std::streamsize>(2 * w * sizeof(float)));
    if (!in) {
      throw std::runtime_error(path.string() + ": truncated at row " + std::to_string(l) + " of " +
                               std::to_string(h));
    }
    for (int k = 0; k < w; ++k) {
      if (!(std::abs(dst[2 * k]) < kFloUnknownThreshold) ||
          !(std::abs(dst[2 * k + 1]) < kFloUnknownThreshold)) {
        dst[2 * k] = dst[2 * k + 1] = std::numeric_limits<float>::quiet_NaN();
      }
    }
  }
  return flow;
}

}  // namespace fbn::nav
