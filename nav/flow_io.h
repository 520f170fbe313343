#pragma once
/// @file
/// Dense optical flow in memory and on disk (Middlebury .flo).
///
/// In memory a flow field is CV_32FC2, (u, v) in pixels per pixel of the first image, u along
/// columns (x, right) and v along rows (y, down). NaN policy: a pixel whose flow is unknown
/// holds NaN in both components. On disk, Middlebury .flo (little-endian float32 tag 202021.25,
/// int32 width, int32 height, then interleaved u, v rows) marks unknown with a value > 1e9; we
/// write kFloUnknown. cv::readOpticalFlow reads what WriteFlo writes.

#include <cstdint>
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace fbn::nav {

/// The value written for an unknown flow component; any |value| > kFloUnknownThreshold reads
/// back as unknown.
inline constexpr float kFloUnknown = 1e10f;
inline constexpr float kFloUnknownThreshold = 1e9f;

/// The bytes of a .flo file holding a CV_32FC2 flow field (NaN → kFloUnknown). Throws
/// std::invalid_argument for a Mat of the wrong type.
std::string EncodeFlo(const cv::Mat& flow);

/// Largest flow field fbn reads or computes, in pixels: 2^24, e.g. 4096 × 4096 (a 4K frame,
/// 3840 × 2160, fits). It bounds the images of fbn flow and fbn depth and the .flo files of fbn
/// flow-eval. Measured with fbn flow, method fbn, about 215 bytes a pixel: 2560 × 1920 peaks at
/// 1.2 GB resident in 1.1 s; 4728 × 3546 (just under 2^24) at 3.7 GB in 10.5 s with the floor
/// prior, 3.6 GB in 8.6 s without; fbn depth there 3.7 GB in 7.6 s, flow-eval 0.5 GB in 0.8 s.
inline constexpr std::int64_t kMaxFlowPixels = std::int64_t{1} << 24;

/// Bytes of a .flo header: the tag, the width and the height.
inline constexpr std::uintmax_t kFloHeaderBytes = 12;

/// Writes a CV_32FC2 flow field as .flo (NaN → kFloUnknown). Writes to a temporary file and
/// renames it, so a failure leaves nothing half-written. Throws std::runtime_error naming the
/// path on an I/O error, std::invalid_argument for a Mat of the wrong type.
void WriteFlo(const std::filesystem::path& path, const cv::Mat& flow);

/// Reads a .flo file into CV_32FC2 (unknown → NaN). The file is opened as nav/input_file.h
/// opens inputs (regular files only), and its size must be exactly kFloHeaderBytes + 8 × width
/// × height with width × height ≤ kMaxFlowPixels, checked before the field is allocated.
/// Throws std::runtime_error (nav::InputFileError) naming the path and what is wrong (missing,
/// not a regular file, bad tag, bad size, a size that disagrees with the header).
cv::Mat ReadFlo(const std::filesystem::path& path);

}  // namespace fbn::nav
