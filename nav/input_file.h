#pragma once
/// @file
/// Input files read by name, safely: one opener for every file fbn reads, and image headers
/// checked before any pixel is decoded.
///
/// InputFile opens with open(O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY) and then fstat()s the
/// open descriptor: a FIFO never blocks the open, and what is checked is what is read (no race
/// between a stat and the open). Anything but a regular file is refused with what it is (a
/// folder, a FIFO, a character device, ...), and so is a file over the caller's byte limit,
/// before anything is allocated for its contents.
///
/// Images: ReadImageHeader takes the width and height from the header of the accepted formats
/// (kAcceptedImageFormats, recognised by their first bytes, not by the file name) so that
/// ReadImageFile refuses an image over the caller's pixel limit before cv::imdecode allocates
/// it. A 439 kB PNG may declare 20000 × 20000 pixels: decoding it takes 400 MB as 8-bit grey and
/// 3.2 GB once converted to a CV_64F grid.
///
/// Every refusal throws InputFileError, whose what() is "PATH: REASON"; the fbn commands report
/// it as bad input (exit 2).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

namespace fbn::nav {

/// Largest text input: a scene or B12 YAML file, a pose.json or motion.json. The library's
/// largest scene is 2.8 kB and a pose.json 2 kB; yaml-cpp's worst case, a 1 MiB file of one
/// flow sequence "[1,1,...]", peaks at 350 MB resident in 0.6 s (4 MiB: 1.1 GB in 2.2 s).
inline constexpr std::uintmax_t kMaxTextFileBytes = std::uintmax_t{1} << 20;

/// Largest image file: room for the largest accepted image (kMaxFlowPixels, nav/flow_io.h)
/// stored uncompressed at 16 bits in 4 channels (128 MiB), twice over.
inline constexpr std::uintmax_t kMaxImageFileBytes = std::uintmax_t{256} << 20;

/// The image formats ReadImageFile accepts, for messages and docs.
inline constexpr char kAcceptedImageFormats[] = "PNG, JPEG, TIFF, BMP, PBM/PGM/PPM";

/// A file that cannot be read as input. what() is "PATH: REASON".
class InputFileError : public std::runtime_error {
 public:
  InputFileError(const std::filesystem::path& path, const std::string& reason);
  const std::filesystem::path& path() const { return path_; }
  /// What is wrong, without the path ("is a folder, not a file").
  const std::string& reason() const { return reason_; }

 private:
  std::filesystem::path path_;
  std::string reason_;
};

/// An open regular file of at most a stated size.
class InputFile {
 public:
  /// Opens `path` for reading. Throws InputFileError unless it names a regular file of at most
  /// `max_bytes` bytes: "no such file", "permission denied", "is a folder, not a file", "is a
  /// FIFO (named pipe), not a regular file", "is a character device, ...", "is N bytes, over
  /// the limit of M".
  InputFile(const std::filesystem::path& path, std::uintmax_t max_bytes);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::filesystem::path& path() const { return path_; }
  /// The size fstat() reported at open.
  std::uintmax_t size_bytes() const { return size_bytes_; }

  /// Reads up to `n` bytes into `dst`; returns how many were read (fewer only at the end of the
  /// file). Throws InputFileError on a read error or once more than the byte limit has been read
  /// (a file that grew after it was opened).
  std::size_t Read(void* dst, std::size_t n);

  /// Reads from the current position to the end of the file (limits as Read).
  std::string ReadRest();

 private:
  std::filesystem::path path_;
  std::uintmax_t max_bytes_ = 0;
  std::uintmax_t size_bytes_ = 0;
  std::uintmax_t read_bytes_ = 0;
  int fd_ = -1;
};

/// The whole of a regular file of at most `max_bytes` (InputFile's checks and errors).
std::string ReadInputFile(const std::filesystem::path& path, std::uintmax_t max_bytes);

/// The Levenshtein distance between a and b (insertions, deletions and substitutions of one
/// byte each): what "did you mean" hints for a misspelt key in an input file are ranked by.
std::size_t EditDistance(std::string_view a, std::string_view b);

enum class ImageFormat { kPng, kJpeg, kTiff, kBmp, kNetpbm };

/// "PNG", "JPEG", "TIFF", "BMP" or "PBM/PGM/PPM".
std::string_view ImageFormatName(ImageFormat format);

/// What an image file's header declares.
struct ImageHeader {
  ImageFormat format = ImageFormat::kPng;
  std::int64_t width_px = 0;
  std::int64_t height_px = 0;
  /// width × height, saturated at the largest std::int64_t (a header may declare 2^32 a side).
  std::int64_t pixels() const {
    constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
    return height_px > 0 && width_px > kMax / height_px ? kMax : width_px * height_px;
  }
};

/// The format and size declared by the first bytes of an image file (`bytes`: the file, or at
/// least its header). Throws InputFileError naming `path` for an empty file, a format not in
/// kAcceptedImageFormats (naming the accepted ones), a header cut short, or a width or height
/// that is zero or negative.
ImageHeader ReadImageHeader(const std::filesystem::path& path, std::string_view bytes);

/// Reads an image file (at most kMaxImageFileBytes), checks its header's size against
/// `max_pixels`, then decodes it with cv::imdecode(`imread_flags`). Throws InputFileError for
/// everything InputFile and ReadImageHeader refuse, for an image over `max_pixels` ("is a
/// 20000x20000 PNG (400000000 pixels), over the limit of ... pixels"), and for data that does
/// not decode.
cv::Mat ReadImageFile(const std::filesystem::path& path, std::int64_t max_pixels, int imread_flags);

}  // namespace fbn::nav
