#include "nav/flow_io.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "nav/input_file.h"

namespace fbn::nav {
namespace {

constexpr float kFloTag = 202021.25f;

}  // namespace

std::string EncodeFlo(const cv::Mat& flow) {
  if (flow.type() != CV_32FC2 || flow.empty()) {
    throw std::invalid_argument("EncodeFlo: flow must be a non-empty CV_32FC2 Mat");
  }
  const std::int32_t w = flow.cols;
  const std::int32_t h = flow.rows;
  std::string bytes;
  bytes.reserve(sizeof kFloTag + sizeof w + sizeof h +
                2 * sizeof(float) * static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  const auto append = [&bytes](const void* data, std::size_t size) {
    bytes.append(static_cast<const char*>(data), size);
  };
  append(&kFloTag, sizeof kFloTag);
  append(&w, sizeof w);
  append(&h, sizeof h);
  std::vector<float> row(2 * static_cast<std::size_t>(w));
  for (int l = 0; l < h; ++l) {
    const float* src = flow.ptr<float>(l);
    for (int i = 0; i < 2 * w; ++i) row[i] = std::isfinite(src[i]) ? src[i] : kFloUnknown;
    append(row.data(), row.size() * sizeof(float));
  }
  return bytes;
}

void WriteFlo(const std::filesystem::path& path, const cv::Mat& flow) {
  const std::string bytes = EncodeFlo(flow);
  const std::filesystem::path tmp = path.string() + ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path.string() + ": cannot open for writing");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::filesystem::remove(tmp);
      throw std::runtime_error(path.string() + ": write failed");
    }
  }
  std::filesystem::rename(tmp, path);
}

cv::Mat ReadFlo(const std::filesystem::path& path) {
  constexpr std::uintmax_t kBytesPerPixel = 2 * sizeof(float);
  InputFile in(path, kFloHeaderBytes + kBytesPerPixel * kMaxFlowPixels);
  std::array<char, kFloHeaderBytes> header{};
  if (in.Read(header.data(), header.size()) != header.size()) {
    throw InputFileError(path, "too short for a .flo header (12 bytes)");
  }
  float tag = 0.0f;
  std::int32_t w = 0;
  std::int32_t h = 0;
  std::memcpy(&tag, header.data(), sizeof tag);
  std::memcpy(&w, header.data() + sizeof tag, sizeof w);
  std::memcpy(&h, header.data() + sizeof tag + sizeof w, sizeof h);
  if (tag != kFloTag) {
    throw InputFileError(
        path, "not a Middlebury .flo file (tag " + std::to_string(tag) + ", expected 202021.25)");
  }
  const std::string size = std::to_string(w) + "x" + std::to_string(h);
  const std::int64_t pixels = std::int64_t{w} * h;
  if (w <= 0 || h <= 0 || pixels > kMaxFlowPixels) {
    throw InputFileError(path, "bad .flo size " + size + " (width and height positive, at most " +
                                   std::to_string(kMaxFlowPixels) + " pixels)");
  }
  const std::uintmax_t expected = kFloHeaderBytes + kBytesPerPixel * pixels;
  if (in.size_bytes() != expected) {
    throw InputFileError(path, "declares " + size + " (" + std::to_string(expected) +
                                   " bytes) but the file has " + std::to_string(in.size_bytes()) +
                                   " bytes");
  }
  cv::Mat flow(h, w, CV_32FC2);
  for (int l = 0; l < h; ++l) {
    float* dst = flow.ptr<float>(l);
    const std::size_t row_bytes = kBytesPerPixel * static_cast<std::size_t>(w);
    if (in.Read(dst, row_bytes) != row_bytes) {
      throw InputFileError(path,
                           "truncated at row " + std::to_string(l) + " of " + std::to_string(h));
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
