// The input-file opener and the image-header reader (nav/input_file.h) on real files: regular
// files, a folder, a FIFO, /dev/zero, a socket, symbolic links, files over a byte limit, images
// written by OpenCV in every accepted format, and headers patched to declare huge sizes.
#include "nav/input_file.h"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

namespace fbn::nav {
namespace {

namespace fs = std::filesystem;

/// Longest an open of a non-regular file may take: it must not wait for a writer or a device.
constexpr auto kPromptOpen = std::chrono::seconds(2);
/// Longest the refusal of a header-bombed image may take (it decodes nothing).
constexpr double kMaxRefusal_s = 0.5;
/// A byte limit for the tests of InputFile's limit.
constexpr std::uintmax_t kSmallLimitBytes = 100;
/// Sizes of the small test images.
constexpr int kWidth_px = 37;
constexpr int kHeight_px = 23;
/// Pixel limit that admits the small test images.
constexpr std::int64_t kSmallImagePixels = kWidth_px * kHeight_px;
/// Offsets of the width and height in a PNG (after the signature and the IHDR length and tag).
constexpr std::size_t kPngWidthAt = 16;
constexpr std::size_t kPngHeightAt = 20;

class InputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("fbn_input_file_test_" + std::to_string(getpid())) /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_.parent_path()); }

  fs::path Write(const std::string& name, const std::string& bytes) const {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return dir_ / name;
  }
  std::string Read(const fs::path& path) const {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  /// A noise image of kWidth_px × kHeight_px written by OpenCV as `name` (format by extension).
  fs::path WriteImage(const std::string& name, int type = CV_8UC1) const {
    cv::Mat image(kHeight_px, kWidth_px, type);
    cv::randu(image, 0, type == CV_16UC1 ? 65535 : 255);
    EXPECT_TRUE(cv::imwrite((dir_ / name).string(), image)) << name;
    return dir_ / name;
  }
  fs::path dir_;
};

/// The reason InputFile(path) gives, or "" when it opens.
std::string OpenReason(const fs::path& path, std::uintmax_t max_bytes = kSmallLimitBytes) {
  try {
    InputFile file(path, max_bytes);
    return "";
  } catch (const InputFileError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_EQ(std::string(e.what()), path.string() + ": " + e.reason());
    return e.reason();
  }
}

/// The message ReadImageHeader or ReadImageFile throws, or "" when it succeeds.
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
    return "";
  } catch (const InputFileError& e) {
    return e.what();
  }
}

void PutBigEndian32(std::string& bytes, std::size_t at, std::uint32_t value) {
  for (int k = 0; k < 4; ++k) bytes[at + k] = static_cast<char>((value >> (24 - 8 * k)) & 0xFF);
}

TEST_F(InputFileTest, ReadsARegularFileWhole) {
  const fs::path path = Write("a.txt", "hello\nworld\n");
  EXPECT_EQ(ReadInputFile(path, kSmallLimitBytes), "hello\nworld\n");
  InputFile file(path, kSmallLimitBytes);
  EXPECT_EQ(file.size_bytes(), 12u);
  char first[5];
  EXPECT_EQ(file.Read(first, sizeof first), sizeof first);
  EXPECT_EQ(std::string(first, sizeof first), "hello");
  EXPECT_EQ(file.ReadRest(), "\nworld\n");
  EXPECT_EQ(file.Read(first, sizeof first), 0u) << "at the end of the file";
  EXPECT_EQ(ReadInputFile(Write("empty", ""), kSmallLimitBytes), "");
}

TEST_F(InputFileTest, RefusesWhatIsNotThereOrNotAFile) {
  EXPECT_EQ(OpenReason(dir_ / "missing"), "no such file");
  const fs::path file = Write("f", "x");
  EXPECT_EQ(OpenReason(file / "below"), "no such file (a part of the path is not a folder)");
  EXPECT_EQ(OpenReason(dir_), "is a folder, not a file");
  EXPECT_EQ(OpenReason("/dev/zero"), "is a character device, not a regular file");
  fs::create_symlink(dir_ / "nowhere", dir_ / "dangling");
  EXPECT_EQ(OpenReason(dir_ / "dangling"), "no such file");
  fs::create_symlink(dir_, dir_ / "to_folder");
  EXPECT_EQ(OpenReason(dir_ / "to_folder"), "is a folder, not a file");
  fs::create_symlink(file, dir_ / "to_file");
  EXPECT_EQ(OpenReason(dir_ / "to_file"), "");
}

TEST_F(InputFileTest, RefusesAFifoWithoutWaitingForAWriter) {
  const fs::path fifo = dir_ / "fifo";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  fs::create_symlink(fifo, dir_ / "to_fifo");
  for (const fs::path& path : {fifo, dir_ / "to_fifo"}) {
    auto reason = std::async(std::launch::async, [&] { return OpenReason(path); });
    if (reason.wait_for(kPromptOpen) != std::future_status::ready) {
      // Release the blocked open so the test can fail instead of hanging.
      const int fd = open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
      if (fd >= 0) close(fd);
      FAIL() << path << ": the open blocked";
    }
    EXPECT_EQ(reason.get(), "is a FIFO (named pipe), not a regular file") << path;
  }
}

TEST_F(InputFileTest, RefusesASocket) {
  const fs::path path = dir_ / "sock";
  const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  ASSERT_LT(path.string().size(), sizeof address.sun_path);
  std::strncpy(address.sun_path, path.c_str(), sizeof address.sun_path - 1);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0)
      << std::strerror(errno);
  EXPECT_EQ(OpenReason(path), "is a socket, not a regular file");
  close(fd);
}

TEST_F(InputFileTest, RefusesAnUnreadableFile) {
  if (geteuid() == 0) GTEST_SKIP() << "running as root: file permissions do not stop reads";
  const fs::path path = Write("secret", "x");
  fs::permissions(path, fs::perms::none);
  EXPECT_EQ(OpenReason(path), "permission denied");
}

TEST_F(InputFileTest, StatesTheByteLimitBeforeReading) {
  const fs::path at_limit = Write("at", std::string(kSmallLimitBytes, 'a'));
  EXPECT_EQ(OpenReason(at_limit), "");
  const fs::path over = Write("over", std::string(kSmallLimitBytes + 1, 'a'));
  const std::string reason = OpenReason(over);
  EXPECT_EQ(reason, "is 101 bytes, over the limit of 100 bytes for this input");
  // A huge sparse file is refused from its size alone.
  const fs::path sparse = dir_ / "sparse";
  { std::ofstream(sparse) << ""; }
  fs::resize_file(sparse, std::uintmax_t{1} << 40);
  EXPECT_EQ(OpenReason(sparse, kMaxTextFileBytes),
            "is 1.0 TiB (1099511627776 bytes), over the limit of 1.0 MiB (1048576 bytes) for "
            "this input");
}

TEST_F(InputFileTest, ReadsEveryAcceptedFormatsHeaderAndDecodes) {
  const std::pair<const char*, ImageFormat> cases[] = {
      {"a.png", ImageFormat::kPng},    {"a.jpg", ImageFormat::kJpeg},
      {"a.tiff", ImageFormat::kTiff},  {"a.bmp", ImageFormat::kBmp},
      {"a.pgm", ImageFormat::kNetpbm}, {"a.pbm", ImageFormat::kNetpbm},
  };
  for (const auto& [name, format] : cases) {
    const fs::path path = WriteImage(name);
    const ImageHeader header = ReadImageHeader(path, Read(path));
    EXPECT_EQ(header.format, format) << name;
    EXPECT_EQ(header.width_px, kWidth_px) << name;
    EXPECT_EQ(header.height_px, kHeight_px) << name;
    const cv::Mat image = ReadImageFile(path, kSmallImagePixels, cv::IMREAD_GRAYSCALE);
    EXPECT_EQ(image.cols, kWidth_px) << name;
    EXPECT_EQ(image.rows, kHeight_px) << name;
  }
  const fs::path colour = WriteImage("c.ppm", CV_8UC3);
  EXPECT_EQ(ReadImageHeader(colour, Read(colour)).width_px, kWidth_px);
  EXPECT_EQ(ReadImageFile(colour, kSmallImagePixels, cv::IMREAD_GRAYSCALE).type(), CV_8UC1);
  const fs::path deep = WriteImage("d.png", CV_16UC1);
  EXPECT_EQ(ReadImageFile(deep, kSmallImagePixels, cv::IMREAD_ANYDEPTH).type(), CV_16UC1);
}

TEST_F(InputFileTest, ReadsHandMadeHeaders) {
  // Netpbm with comments between the fields.
  EXPECT_EQ(ReadImageHeader("x.pgm", "P2\n# made by hand\n3 # width\n 2\n255\n").width_px, 3);
  EXPECT_EQ(ReadImageHeader("x.pgm", "P5 640\n480 255\n").height_px, 480);
  // Absurd sizes saturate instead of overflowing.
  EXPECT_EQ(ReadImageHeader("x.pgm", "P5 99999999999999999999 99999999999999999999 255\n").pixels(),
            std::numeric_limits<std::int64_t>::max());
  // A big-endian TIFF: one IFD, ImageWidth as SHORT 300, ImageLength as LONG 200.
  const std::string tiff(
      "MM\0*\0\0\0\x08\0\x02"
      "\x01\x00\0\x03\0\0\0\x01\x01\x2c\0\0"
      "\x01\x01\0\x04\0\0\0\x01\0\0\0\xc8",
      34);
  const ImageHeader t = ReadImageHeader("x.tiff", tiff);
  EXPECT_EQ(t.format, ImageFormat::kTiff);
  EXPECT_EQ(t.width_px, 300);
  EXPECT_EQ(t.height_px, 200);
  // A BMP stored top-down declares a negative height.
  const fs::path bmp = WriteImage("t.bmp");
  std::string bytes = Read(bmp);
  const std::int32_t top_down = -kHeight_px;
  std::memcpy(bytes.data() + 22, &top_down, sizeof top_down);
  EXPECT_EQ(ReadImageHeader(bmp, bytes).height_px, kHeight_px);
}

TEST_F(InputFileTest, RefusesAHugePngFromItsHeader) {
  const fs::path png = WriteImage("a.png");
  for (const std::uint32_t side : {20000u, 70000u}) {
    std::string bytes = Read(png);
    PutBigEndian32(bytes, kPngWidthAt, side);
    PutBigEndian32(bytes, kPngHeightAt, side);
    const fs::path bomb = Write("bomb.png", bytes);
    const ImageHeader header = ReadImageHeader(bomb, bytes);
    EXPECT_EQ(header.pixels(), std::int64_t{side} * side);
    const auto start = std::chrono::steady_clock::now();
    const std::string error =
        ErrorOf([&] { ReadImageFile(bomb, std::int64_t{1} << 24, cv::IMREAD_GRAYSCALE); });
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::string size = std::to_string(side) + "x" + std::to_string(side) + " PNG";
    EXPECT_NE(error.find(bomb.string() + ": is a " + size), std::string::npos) << error;
    EXPECT_NE(error.find("over the limit of 16777216 pixels"), std::string::npos) << error;
    EXPECT_LT(elapsed_s, kMaxRefusal_s);
  }
}

TEST_F(InputFileTest, RefusesTruncatedAndMalformedHeaders) {
  const fs::path png = WriteImage("a.png");
  const fs::path jpg = WriteImage("a.jpg");
  const fs::path tiff = WriteImage("a.tiff");
  const std::string png_bytes = Read(png), jpg_bytes = Read(jpg), tiff_bytes = Read(tiff);
  const std::pair<std::string, std::string> cases[] = {
      {png_bytes.substr(0, 20), "truncated or malformed PNG header"},
      {jpg_bytes.substr(0, 2), "truncated or malformed JPEG header"},
      {"\xff\xd8\xff\xda\0\x02", "truncated or malformed JPEG header"},  // scan before frame
      {tiff_bytes.substr(0, 8), "truncated or malformed TIFF header"},
      {"BM\0\0", "truncated or malformed BMP header"},
      {"P5\n12", "truncated or malformed PBM/PGM/PPM header"},
      {"P6 x 5\n", "truncated or malformed PBM/PGM/PPM header"},
  };
  for (const auto& [bytes, expected] : cases) {
    const std::string error = ErrorOf([&] { ReadImageHeader("x", bytes); });
    EXPECT_NE(error.find("x: has a " + expected), std::string::npos) << expected << " / " << error;
  }
  std::string zero = png_bytes;
  PutBigEndian32(zero, kPngWidthAt, 0);
  EXPECT_NE(ErrorOf([&] {
              ReadImageHeader("z.png", zero);
            }).find("declares a 0x" + std::to_string(kHeight_px) + " PNG image"),
            std::string::npos);
}

TEST_F(InputFileTest, RefusesOtherFormatsNamingTheAcceptedOnes) {
  const std::string accepted = "(accepted: PNG, JPEG, TIFF, BMP, PBM/PGM/PPM)";
  const std::pair<std::string, std::string> cases[] = {
      {"GIF89a\x01\0\x01\0", "is a GIF image, not an accepted format " + accepted},
      {std::string("RIFF\x10\0\0\0WEBPVP8 ", 16), "is a WebP image"},
      {"P7\nWIDTH 4\n", "is a PAM image"},
      {std::string("II+\0\x08\0\0\0", 8), "is a BigTIFF image"},
      {"not an image at all", "is not an image in an accepted format " + accepted},
      {"", "is empty, not an image"},
  };
  for (const auto& [bytes, expected] : cases) {
    const std::string error = ErrorOf([&] { ReadImageHeader("x", bytes); });
    EXPECT_NE(error.find(expected), std::string::npos) << expected << " / " << error;
  }
}

TEST_F(InputFileTest, RefusesDataThatDoesNotDecode) {
  std::string bytes = Read(WriteImage("a.png"));
  for (std::size_t k = bytes.size() / 2; k < bytes.size(); ++k) bytes[k] = 'x';
  const fs::path corrupt = Write("corrupt.png", bytes);
  const std::string error =
      ErrorOf([&] { ReadImageFile(corrupt, kSmallImagePixels, cv::IMREAD_GRAYSCALE); });
  EXPECT_NE(error.find("corrupt.png: is a 37x23 PNG that does not decode"), std::string::npos)
      << error;
  // The pixel limit is inclusive and applies to the header's size.
  const fs::path png = WriteImage("b.png");
  EXPECT_NO_THROW(ReadImageFile(png, kSmallImagePixels, cv::IMREAD_GRAYSCALE));
  EXPECT_NE(ErrorOf([&] {
              ReadImageFile(png, kSmallImagePixels - 1, cv::IMREAD_GRAYSCALE);
            }).find("over the limit of " + std::to_string(kSmallImagePixels - 1)),
            std::string::npos);
}

}  // namespace
}  // namespace fbn::nav
