#include "nav/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <vector>

#include <opencv2/imgcodecs.hpp>

namespace fbn::nav {
namespace {

using namespace std::string_view_literals;

constexpr std::size_t kReadChunkBytes = std::size_t{1} << 16;

/// "100 bytes", "1.0 MiB (1048576 bytes)".
std::string DescribeBytes(std::uintmax_t bytes) {
  constexpr double kStep = 1024.0;
  constexpr std::array<const char*, 4> kUnits = {"KiB", "MiB", "GiB", "TiB"};
  if (static_cast<double>(bytes) < kStep) return std::to_string(bytes) + " bytes";
  double value = static_cast<double>(bytes) / kStep;
  std::size_t unit = 0;
  while (value >= kStep && unit + 1 < kUnits.size()) {
    value /= kStep;
    ++unit;
  }
  char text[64];
  std::snprintf(text, sizeof text, "%.1f %s (%ju bytes)", value, kUnits[unit], bytes);
  return text;
}

/// Why open() failed, in words a user can act on.
std::string OpenFailure(const std::filesystem::path& path, int error) {
  switch (error) {
    case ENOENT:
      return "no such file";
    case ENOTDIR:
      return "no such file (a part of the path is not a folder)";
    case EACCES:
    case EPERM:
      return "permission denied";
    case ELOOP:
      return "too many levels of symbolic links";
    case ENXIO: {
      struct stat st {};
      if (stat(path.c_str(), &st) == 0 && S_ISSOCK(st.st_mode)) {
        return "is a socket, not a regular file";
      }
      return "is a device that is not there (no such device)";
    }
    default:
      return std::string("cannot open: ") + std::strerror(error);
  }
}

/// Why a file of this mode is not accepted; empty for a regular file.
std::string NotRegular(mode_t mode) {
  if (S_ISREG(mode)) return {};
  if (S_ISDIR(mode)) return "is a folder, not a file";
  if (S_ISFIFO(mode)) return "is a FIFO (named pipe), not a regular file";
  if (S_ISCHR(mode)) return "is a character device, not a regular file";
  if (S_ISBLK(mode)) return "is a block device, not a regular file";
  if (S_ISSOCK(mode)) return "is a socket, not a regular file";
  return "is not a regular file";
}

// ---- image headers -------------------------------------------------------------------------

/// Bounds-checked reads of a header; nullopt past its end.
class HeaderBytes {
 public:
  explicit HeaderBytes(std::string_view bytes) : bytes_(bytes) {}
  std::size_t size() const { return bytes_.size(); }
  std::optional<std::uint32_t> Byte(std::size_t at) const {
    if (at >= bytes_.size()) return std::nullopt;
    return static_cast<unsigned char>(bytes_[at]);
  }
  /// An unsigned integer of `count` bytes at `at`, big- or little-endian.
  std::optional<std::uint32_t> Uint(std::size_t at, int count, bool big_endian) const {
    if (at > bytes_.size() || bytes_.size() - at < static_cast<std::size_t>(count)) {
      return std::nullopt;
    }
    std::uint32_t value = 0;
    for (int k = 0; k < count; ++k) {
      const std::uint32_t b =
          static_cast<unsigned char>(bytes_[at + (big_endian ? k : count - 1 - k)]);
      value = (value << 8) | b;
    }
    return value;
  }
  bool StartsWith(std::string_view prefix) const {
    return bytes_.substr(0, prefix.size()) == prefix;
  }

 private:
  std::string_view bytes_;
};

struct Size {
  std::int64_t width_px = 0;
  std::int64_t height_px = 0;
};

/// PNG: the signature, then the IHDR chunk: length, "IHDR", width and height (big-endian).
std::optional<Size> PngSize(const HeaderBytes& b) {
  constexpr std::size_t kChunkTypeAt = 12, kWidthAt = 16, kHeightAt = 20;
  constexpr std::uint32_t kIhdr = 0x49484452u;  // "IHDR"
  const auto w = b.Uint(kWidthAt, 4, true), h = b.Uint(kHeightAt, 4, true);
  if (!w || !h || b.Uint(kChunkTypeAt, 4, true) != kIhdr) return std::nullopt;
  return Size{*w, *h};
}

bool IsJpegFrameMarker(std::uint32_t marker) {
  // SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC).
  return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

/// JPEG: segments after SOI until the frame header (SOFn): length, precision, height, width.
std::optional<Size> JpegSize(const HeaderBytes& b) {
  constexpr std::size_t kSoiBytes = 2;
  // Offsets in a frame header from its length field: the length (2), the precision (1).
  constexpr std::size_t kFrameHeightAt = 3, kFrameWidthAt = 5;
  std::size_t at = kSoiBytes;
  for (;;) {
    if (b.Byte(at) != 0xFFu) return std::nullopt;
    while (b.Byte(at) == 0xFFu) ++at;  // fill bytes
    const auto marker = b.Byte(at);
    if (!marker) return std::nullopt;
    ++at;
    const bool standalone = (*marker >= 0xD0 && *marker <= 0xD7) || *marker == 0x01;
    if (standalone) continue;
    if (*marker == 0xD9 || *marker == 0xDA) return std::nullopt;  // EOI, SOS: no frame header
    const auto length = b.Uint(at, 2, true);
    if (!length || *length < 2) return std::nullopt;
    if (IsJpegFrameMarker(*marker)) {
      const auto h = b.Uint(at + kFrameHeightAt, 2, true), w = b.Uint(at + kFrameWidthAt, 2, true);
      if (!w || !h) return std::nullopt;
      return Size{*w, *h};
    }
    at += *length;
  }
}

/// TIFF: the first IFD's ImageWidth (256) and ImageLength (257), SHORT or LONG.
std::optional<Size> TiffSize(const HeaderBytes& b, bool big_endian) {
  constexpr std::uint32_t kImageWidth = 256, kImageLength = 257, kShort = 3, kLong = 4;
  constexpr std::size_t kFirstIfdOffsetAt = 4, kEntryCountBytes = 2, kEntryBytes = 12;
  constexpr std::size_t kEntryTypeAt = 2, kEntryValueAt = 8;
  const auto ifd = b.Uint(kFirstIfdOffsetAt, 4, big_endian);
  const auto count = ifd ? b.Uint(*ifd, 2, big_endian) : std::nullopt;
  if (!count) return std::nullopt;
  std::optional<std::uint32_t> width, height;
  for (std::uint32_t k = 0; k < *count; ++k) {
    const std::size_t entry = *ifd + kEntryCountBytes + k * kEntryBytes;
    const auto tag = b.Uint(entry, 2, big_endian);
    const auto type = b.Uint(entry + kEntryTypeAt, 2, big_endian);
    if (!tag || !type) return std::nullopt;
    if (*tag != kImageWidth && *tag != kImageLength) continue;
    const auto value = *type == kShort  ? b.Uint(entry + kEntryValueAt, 2, big_endian)
                       : *type == kLong ? b.Uint(entry + kEntryValueAt, 4, big_endian)
                                        : std::nullopt;
    if (!value) return std::nullopt;
    (*tag == kImageWidth ? width : height) = value;
  }
  if (!width || !height) return std::nullopt;
  return Size{*width, *height};
}

/// BMP: the DIB header after the 14-byte file header; OS/2 1.x (12 bytes) has 16-bit sizes,
/// the others signed 32-bit ones (a negative height: rows stored top-down).
std::optional<Size> BmpSize(const HeaderBytes& b) {
  constexpr std::uint32_t kCoreHeaderBytes = 12;
  constexpr std::size_t kDibSizeAt = 14, kWidthAt = 18, kCoreHeightAt = 20, kHeightAt = 22;
  const auto dib = b.Uint(kDibSizeAt, 4, false);
  if (!dib) return std::nullopt;
  if (*dib == kCoreHeaderBytes) {
    const auto w = b.Uint(kWidthAt, 2, false), h = b.Uint(kCoreHeightAt, 2, false);
    if (!w || !h) return std::nullopt;
    return Size{*w, *h};
  }
  const auto w = b.Uint(kWidthAt, 4, false), h = b.Uint(kHeightAt, 4, false);
  if (!w || !h) return std::nullopt;
  const auto h_signed = static_cast<std::int64_t>(static_cast<std::int32_t>(*h));
  return Size{static_cast<std::int32_t>(*w), h_signed < 0 ? -h_signed : h_signed};
}

/// Netpbm P1..P6: "Pn", then width and height as decimal text, separated by whitespace and
/// '#' comments.
std::optional<Size> NetpbmSize(std::string_view text) {
  constexpr std::int64_t kAbsurdSide = std::int64_t{1} << 40;
  std::size_t at = 2;
  std::array<std::int64_t, 2> values{};
  for (std::int64_t& value : values) {
    for (;;) {
      while (at < text.size() && std::isspace(static_cast<unsigned char>(text[at]))) ++at;
      if (at >= text.size() || text[at] != '#') break;
      while (at < text.size() && text[at] != '\n' && text[at] != '\r') ++at;
    }
    if (at >= text.size() || !std::isdigit(static_cast<unsigned char>(text[at]))) {
      return std::nullopt;
    }
    for (; at < text.size() && std::isdigit(static_cast<unsigned char>(text[at])); ++at) {
      value = std::min(kAbsurdSide, value * 10 + (text[at] - '0'));
    }
  }
  return Size{values[0], values[1]};
}

/// Formats known by their first bytes that are not accepted, for a precise refusal.
std::string_view RefusedFormatName(const HeaderBytes& b) {
  if (b.StartsWith("RIFF"sv) && b.Uint(8, 4, true) == 0x57454250u /* "WEBP" */) return "WebP";
  if (b.StartsWith("GIF8"sv)) return "GIF";
  if (b.StartsWith("\x76\x2f\x31\x01"sv)) return "OpenEXR";
  if (b.StartsWith("#?RADIANCE"sv) || b.StartsWith("#?RGBE"sv)) return "Radiance HDR";
  if (b.StartsWith("\x00\x00\x00\x0cjP  "sv) || b.StartsWith("\xff\x4f\xff\x51"sv)) {
    return "JPEG 2000";
  }
  if (b.StartsWith("P7"sv)) return "PAM";
  if (b.StartsWith("PF"sv) || b.StartsWith("Pf"sv)) return "PFM";
  if (b.StartsWith("II+\0"sv) || b.StartsWith("MM\0+"sv)) return "BigTIFF";
  return {};
}

/// The format by its first bytes; nullopt when it is not an accepted one.
std::optional<ImageFormat> FormatOf(const HeaderBytes& b) {
  if (b.StartsWith("\x89PNG\r\n\x1a\n"sv)) return ImageFormat::kPng;
  if (b.StartsWith("\xff\xd8"sv)) return ImageFormat::kJpeg;
  if (b.StartsWith("II*\0"sv) || b.StartsWith("MM\0*"sv)) return ImageFormat::kTiff;
  if (b.StartsWith("BM"sv)) return ImageFormat::kBmp;
  const auto digit = b.Byte(1);
  if (b.StartsWith("P"sv) && digit && *digit >= '1' && *digit <= '6') return ImageFormat::kNetpbm;
  return std::nullopt;
}

}  // namespace

InputFileError::InputFileError(const std::filesystem::path& path, const std::string& reason)
    : std::runtime_error(path.string() + ": " + reason), path_(path), reason_(reason) {}

InputFile::InputFile(const std::filesystem::path& path, std::uintmax_t max_bytes)
    : path_(path), max_bytes_(max_bytes) {
  fd_ = open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd_ < 0) throw InputFileError(path, OpenFailure(path, errno));
  struct stat st {};
  std::string problem;
  if (fstat(fd_, &st) != 0) {
    problem = std::string("cannot stat: ") + std::strerror(errno);
  } else if (problem = NotRegular(st.st_mode); problem.empty()) {
    size_bytes_ = static_cast<std::uintmax_t>(st.st_size);
    if (size_bytes_ > max_bytes_) {
      problem = "is " + DescribeBytes(size_bytes_) + ", over the limit of " +
                DescribeBytes(max_bytes_) + " for this input";
    }
  }
  if (!problem.empty()) {
    close(fd_);
    fd_ = -1;
    throw InputFileError(path, problem);
  }
}

InputFile::~InputFile() {
  if (fd_ >= 0) close(fd_);
}

std::size_t InputFile::Read(void* dst, std::size_t n) {
  char* out = static_cast<char*>(dst);
  std::size_t done = 0;
  while (done < n) {
    const ssize_t got = read(fd_, out + done, n - done);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw InputFileError(path_, std::string("read failed: ") + std::strerror(errno));
    if (got == 0) break;
    done += static_cast<std::size_t>(got);
    read_bytes_ += static_cast<std::uintmax_t>(got);
    if (read_bytes_ > max_bytes_) {
      throw InputFileError(
          path_, "grew past the limit of " + DescribeBytes(max_bytes_) + " while it was read");
    }
  }
  return done;
}

std::string InputFile::ReadRest() {
  std::string text;
  text.reserve(static_cast<std::size_t>(size_bytes_ > read_bytes_ ? size_bytes_ - read_bytes_ : 0));
  std::array<char, kReadChunkBytes> chunk{};
  for (;;) {
    const std::size_t got = Read(chunk.data(), chunk.size());
    text.append(chunk.data(), got);
    if (got < chunk.size()) return text;
  }
}

std::string ReadInputFile(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  InputFile file(path, max_bytes);
  return file.ReadRest();
}

std::string_view ImageFormatName(ImageFormat format) {
  switch (format) {
    case ImageFormat::kPng:
      return "PNG";
    case ImageFormat::kJpeg:
      return "JPEG";
    case ImageFormat::kTiff:
      return "TIFF";
    case ImageFormat::kBmp:
      return "BMP";
    case ImageFormat::kNetpbm:
      return "PBM/PGM/PPM";
  }
  return "image";
}

ImageHeader ReadImageHeader(const std::filesystem::path& path, std::string_view bytes) {
  const std::string accepted = std::string("accepted: ") + kAcceptedImageFormats;
  if (bytes.empty()) throw InputFileError(path, "is empty, not an image");
  const HeaderBytes b(bytes);
  const std::optional<ImageFormat> format = FormatOf(b);
  if (!format) {
    const std::string_view refused = RefusedFormatName(b);
    throw InputFileError(path, refused.empty()
                                   ? "is not an image in an accepted format (" + accepted + ")"
                                   : "is a " + std::string(refused) +
                                         " image, not an accepted format (" + accepted + ")");
  }
  std::optional<Size> size;
  switch (*format) {
    case ImageFormat::kPng:
      size = PngSize(b);
      break;
    case ImageFormat::kJpeg:
      size = JpegSize(b);
      break;
    case ImageFormat::kTiff:
      size = TiffSize(b, b.StartsWith("MM"sv));
      break;
    case ImageFormat::kBmp:
      size = BmpSize(b);
      break;
    case ImageFormat::kNetpbm:
      size = NetpbmSize(bytes);
      break;
  }
  const std::string name(ImageFormatName(*format));
  if (!size) throw InputFileError(path, "has a truncated or malformed " + name + " header");
  if (size->width_px <= 0 || size->height_px <= 0) {
    throw InputFileError(path, "declares a " + std::to_string(size->width_px) + "x" +
                                   std::to_string(size->height_px) + " " + name +
                                   " image (width and height must be positive)");
  }
  return {*format, size->width_px, size->height_px};
}

cv::Mat ReadImageFile(const std::filesystem::path& path, std::int64_t max_pixels,
                      int imread_flags) {
  const std::string bytes = ReadInputFile(path, kMaxImageFileBytes);
  const ImageHeader header = ReadImageHeader(path, bytes);
  const std::string what = "a " + std::to_string(header.width_px) + "x" +
                           std::to_string(header.height_px) + " " +
                           std::string(ImageFormatName(header.format));
  if (header.pixels() > max_pixels) {
    throw InputFileError(path, "is " + what + " (" + std::to_string(header.pixels()) +
                                   " pixels), over the limit of " + std::to_string(max_pixels) +
                                   " pixels for this input");
  }
  cv::Mat image;
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                         const_cast<char*>(bytes.data()));
    image = cv::imdecode(buffer, imread_flags);
  } catch (const cv::Exception& e) {
    throw InputFileError(path, "is " + what + " that does not decode: " + e.what());
  }
  if (image.empty()) throw InputFileError(path, "is " + what + " that does not decode (corrupt?)");
  if (static_cast<std::int64_t>(image.total()) > max_pixels) {
    throw InputFileError(path, "decodes to " + std::to_string(image.cols) + "x" +
                                   std::to_string(image.rows) + " pixels, over the limit of " +
                                   std::to_string(max_pixels));
  }
  return image;
}

std::size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t substitution = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
      diagonal = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, substitution});
    }
  }
  return row[b.size()];
}

}  // namespace fbn::nav
