#pragma once
/// @file
/// Dense optical flow in memory and on disk (Middlebury .flo).
///
/// In memory a flow field is CV_32FC2, (u, v) in pixels per pixel of the first image, u along
/// columns (x, right) and v along rows (y, down). NaN policy: a pixel whose flow is unknown
/// holds NaN in both components. On disk, Middlebury .flo (little-endian float32 tag 202021.25,
/// int32 width, int32 height, then interleaved u, v rows) marks unknown with a value > 1e9; we
/// write kFloUnknown. cv::readOpticalFlow reads what WriteFlo writes.

#include <filesystem>

#include <opencv2/core.hpp>

namespace fbn::nav {

/// The value written for an unknown flow component; any |value| > kFloUnknownThreshold reads
/// back as unknown.
inline constexpr float kFloUnknown = 1e10f;
inline constexpr float kFloUnknownThreshold = 1e9f;

/// Writes a CV_32FC2 flow field as .flo (NaN → kFloUnknown). Writes to a temporary file and
/// renames it, so a failure leaves nothing half-written. Throws std::runtime_error naming the
/// path on an I/O error, std::invalid_argument for a Mat of the wrong type.
void WriteFlo(const std::filesystem::path& path, const cv::Mat& flow);

/// Reads a .flo file into CV_32FC2 (unknown → NaN). Throws std::runtime_error naming the path
/// and what is wrong (missing, bad tag, bad size, truncated).
cv::Mat ReadFlo(const std::filesystem::path& path);

}  // namespace fbn::nav
