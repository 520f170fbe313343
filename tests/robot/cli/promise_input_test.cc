// The promise of docs/cli.md for input files (issue 17, items 6, 7, 11 and 14): small files that
// declare huge images, maps, grids or flow fields, FIFOs, folders and devices given as inputs
// all exit 2 at once, naming the file and what is wrong, within the promise's time and memory,
// leaving nothing behind.
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/robot/fbn_process.h"
#include "tests/robot/promise.h"

namespace {

namespace fs = std::filesystem;
using fbn::test::ExpectBadInput;
using fbn::test::FreshTestDir;
using fbn::test::kPromiseMemory_MB;
using fbn::test::kPromiseTime_s;
using fbn::test::ProcessEnd;
using fbn::test::RunFbnLimited;
using fbn::test::ScratchDir;
using fbn::test::TreeListing;

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
/// The address-space limit of the issue's reproducer (ulimit -v 8388608: 8 GiB).
constexpr std::uint64_t kReproducerAddressSpace_bytes = std::uint64_t{8} << 30;
/// Size of the small, good images the bombs are made from and sit beside.
constexpr int kImageWidth_px = 64;
constexpr int kImageHeight_px = 48;
/// Offsets in a PNG: the IHDR chunk's type, its width and height, and its CRC.
constexpr std::size_t kIhdrTypeAt = 12;
constexpr std::size_t kIhdrWidthAt = 16;
constexpr std::size_t kIhdrHeightAt = 20;
constexpr std::size_t kIhdrCrcAt = 29;
constexpr std::size_t kIhdrTypeAndDataBytes = 17;  ///< "IHDR" and its 13 data bytes

const char* const kScene = FBN_SOURCE_DIR "/scenes/empty_room.yaml";

/// The CRC-32 PNG chunks carry (ISO 3309, as zlib's crc32).
std::uint32_t Crc32(const char* data, std::size_t n) {
  constexpr std::uint32_t kPolynomial = 0xEDB88320u;
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= static_cast<unsigned char>(data[i]);
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ ((crc & 1u) ? kPolynomial : 0u);
  }
  return ~crc;
}

void PutBigEndian32(std::string& bytes, std::size_t at, std::uint32_t value) {
  for (int k = 0; k < 4; ++k) bytes[at + k] = static_cast<char>((value >> (24 - 8 * k)) & 0xFF);
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A deflate bit stream (RFC 1951): values least significant bit first, Huffman codes most
/// significant bit first.
class DeflateBits {
 public:
  void Bits(std::uint32_t value, int count) {
    for (int i = 0; i < count; ++i) Bit((value >> i) & 1u);
  }
  void Code(std::uint32_t code, int length) {
    for (int i = length - 1; i >= 0; --i) Bit((code >> i) & 1u);
  }
  /// A literal byte in the fixed Huffman code.
  void Literal(unsigned char value) {
    constexpr unsigned kFirst9BitLiteral = 144;
    if (value < kFirst9BitLiteral) {
      Code(0x30u + value, 8);
    } else {
      Code(0x190u + (value - kFirst9BitLiteral), 9);
    }
  }
  /// A copy of 258 bytes (length code 285, no extra bits) from `distance` bytes back.
  void Copy258(std::uint32_t distance) {
    constexpr std::array<std::uint32_t, 30> kBase = {
        1,   2,   3,   4,   5,   7,    9,    13,   17,   25,   33,   49,   65,    97,    129,
        193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
    Code(0xC5u, 8);
    std::uint32_t code = 0;
    while (code + 1 < kBase.size() && kBase[code + 1] <= distance) ++code;
    Code(code, 5);
    Bits(distance - kBase[code], code < 4 ? 0 : static_cast<int>(code / 2 - 1));
  }
  std::string Finish() {
    if (used_ != 0) bytes_.push_back(static_cast<char>(current_));
    used_ = current_ = 0;
    return bytes_;
  }

 private:
  void Bit(unsigned bit) {
    current_ |= bit << used_;
    if (++used_ == 8) {
      bytes_.push_back(static_cast<char>(current_));
      used_ = current_ = 0;
    }
  }
  std::string bytes_;
  unsigned current_ = 0;
  int used_ = 0;
};

std::string BigEndian32(std::uint32_t value) {
  std::string bytes(4, '\0');
  PutBigEndian32(bytes, 0, value);
  return bytes;
}

std::string PngChunk(const std::string& type, const std::string& data) {
  const std::string body = type + data;
  return BigEndian32(static_cast<std::uint32_t>(data.size())) + body +
         BigEndian32(Crc32(body.data(), body.size()));
}

/// The zlib stream of `height` rows each of a filter byte 0 and `width` bytes 255, compressed by
/// copies of 258 bytes: within the first row, then of the row above (width + 1 ≤ 32768).
std::string WhiteRowsZlib(std::uint32_t width, std::uint32_t height) {
  constexpr unsigned char kWhite = 255;
  constexpr std::uint32_t kCopyBytes = 258;
  constexpr std::uint32_t kAdlerModulus = 65521;
  const std::uint64_t row_bytes = std::uint64_t{width} + 1;
  const auto byte_at = [&](std::uint64_t at) { return at % row_bytes == 0 ? 0 : kWhite; };
  DeflateBits bits;
  bits.Bits(1, 1);  // the final block
  bits.Bits(1, 2);  // fixed Huffman codes
  bits.Literal(0);
  bits.Literal(kWhite);
  std::uint64_t done = 2;
  const auto copy_until = [&](std::uint64_t end, std::uint32_t distance) {
    for (; end - done >= kCopyBytes; done += kCopyBytes) bits.Copy258(distance);
    for (; done < end; ++done) bits.Literal(byte_at(done));
  };
  copy_until(row_bytes, 1);
  copy_until(row_bytes * height, static_cast<std::uint32_t>(row_bytes));
  bits.Code(0, 7);  // end of block
  // Adler-32 of the rows, one row at a time: a row x_0..x_L-1 adds S = Σ x_i to A and
  // L·A + Σ (L − i) x_i to B.
  const std::uint64_t row_sum = (std::uint64_t{kWhite} * width) % kAdlerModulus;
  const std::uint64_t row_weighted =
      (std::uint64_t{kWhite} * width * (width + 1) / 2) % kAdlerModulus;
  std::uint64_t a = 1, b = 0;
  for (std::uint32_t row = 0; row < height; ++row) {
    b = (b + row_bytes % kAdlerModulus * a + row_weighted) % kAdlerModulus;
    a = (a + row_sum) % kAdlerModulus;
  }
  return std::string("\x78\x01") + bits.Finish() +
         BigEndian32(static_cast<std::uint32_t>(b << 16 | a));
}

/// A valid all-white 8-bit grey PNG of `width` × `height` pixels, a few MB however large: a
/// 20000 × 20000 one is 5 MB and decodes to 400 MB.
fs::path WriteWhitePng(const fs::path& path, std::uint32_t width, std::uint32_t height) {
  constexpr char kBitDepth = 8, kGrey = 0;
  const std::string header = BigEndian32(width) + BigEndian32(height) + kBitDepth + kGrey +
                             std::string(3, '\0');  // deflate, adaptive filters, no interlace
  std::ofstream(path, std::ios::binary)
      << "\x89PNG\r\n\x1a\n"
      << PngChunk("IHDR", header) << PngChunk("IDAT", WhiteRowsZlib(width, height))
      << PngChunk("IEND", "");
  return path;
}

/// A textured 8-bit grey PNG of kImageWidth_px × kImageHeight_px.
fs::path WriteGoodPng(const fs::path& path) {
  cv::Mat image(kImageHeight_px, kImageWidth_px, CV_8UC1);
  cv::randu(image, 0, 255);
  cv::imwrite(path.string(), image);
  return path;
}

/// A well-formed PNG header (signature, IHDR with a correct CRC) declaring `side` × `side`
/// pixels, followed by the small image's data: what a 439 kB 20000 × 20000 PNG looks like until
/// its pixels are decoded.
fs::path WritePngBomb(const fs::path& path, std::uint32_t side) {
  std::string bytes = ReadBytes(WriteGoodPng(path));
  PutBigEndian32(bytes, kIhdrWidthAt, side);
  PutBigEndian32(bytes, kIhdrHeightAt, side);
  PutBigEndian32(bytes, kIhdrCrcAt, Crc32(bytes.data() + kIhdrTypeAt, kIhdrTypeAndDataBytes));
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

/// A .flo that declares `width` × `height` pixels: 12 bytes of header only, or with that many
/// zero flow vectors after it.
fs::path WriteFlo(const fs::path& path, std::int32_t width, std::int32_t height, bool with_pixels) {
  constexpr float kTag = 202021.25f;
  std::string bytes(12, '\0');
  std::memcpy(bytes.data(), &kTag, sizeof kTag);
  std::memcpy(bytes.data() + 4, &width, sizeof width);
  std::memcpy(bytes.data() + 8, &height, sizeof height);
  if (with_pixels) bytes.append(std::size_t{8} * width * height, '\0');
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

/// A pose.json as fbn render writes it, for a camera of the good images' size.
fs::path WritePoseJson(const fs::path& path) {
  std::ofstream(path) << R"({"camera": {"width_px": 64, "height_px": 48, "alpha_x_px": 40.0,
    "alpha_y_px": 40.0, "c_x_px": 31.5, "c_y_px": 23.5},
    "X_WC": {"matrix": [[0, -0.5, 0.8660254037844387, -2.4], [-1, 0, 0, 0],
                        [0, -0.8660254037844387, -0.5, 0.5], [0, 0, 0, 1]]}})";
  return path;
}

fs::path WriteMotionJson(const fs::path& path) {
  std::ofstream(path) << R"({"X_C2C1": {"matrix": [[1, 0, 0, -0.05], [0, 1, 0, 0],
                                                    [0, 0, 1, 0], [0, 0, 0, 1]]}})";
  return path;
}

fs::path MakeFifo(const fs::path& path) {
  EXPECT_EQ(mkfifo(path.c_str(), 0600), 0) << path << ": " << std::strerror(errno);
  return path;
}

TEST(PromiseInputHarness, WhitePngDecodesToWhite) {
  const ScratchDir scratch("white_png");
  const fs::path& dir = scratch.path();
  constexpr int kWidth = 700, kHeight = 300;  // rows longer than one copy, and than 258 · 2
  const cv::Mat image =
      cv::imread(WriteWhitePng(dir / "w.png", kWidth, kHeight).string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(image.size(), cv::Size(kWidth, kHeight));
  ASSERT_EQ(image.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(image != 255), 0);
}

TEST(Promise, Item06_HugePngToPlanAndFlowIsRefusedBeforeDecoding) {
  const ScratchDir scratch("item06_png");
  const fs::path& dir = scratch.path();
  WriteWhitePng(dir / "bomb.png", 20000, 20000);  // a valid PNG of 400 M pixels
  WriteGoodPng(dir / "good.png");
  const std::vector<std::string> named = {"bomb.png", "20000x20000 PNG", "400000000 pixels",
                                          "over the limit of"};
  for (const char* planner : {"df", "potential", "harmonic", "astar"}) {
    ExpectBadInput({"plan", "bomb.png", "--start", "1,1", "--goal", "2,2", "--planner", planner,
                    "--out", "plan_out"},
                   dir, named);
  }
  ExpectBadInput({"flow", "bomb.png", "good.png", "--no-prior", "--out", "f.flo"}, dir, named);
  ExpectBadInput({"flow", "good.png", "bomb.png", "--method", "dis-medium", "--out", "f.flo"}, dir,
                 named);
  WriteMotionJson(dir / "motion.json");
  WritePoseJson(dir / "pose.json");
  ExpectBadInput({"flow", "bomb.png", "good.png", "--motion-json", "motion.json", "--camera",
                  "pose.json", "--out", "f.flo"},
                 dir, named);
}

TEST(Promise, Item06_MapHeaderOverTheCellLimitIsRefusedBeforeAllocating) {
  const ScratchDir scratch("item06_map");
  const fs::path& dir = scratch.path();
  std::ofstream(dir / "huge.map") << "type octile\nheight 16384\nwidth 16384\nmap\n";
  ExpectBadInput({"plan", "huge.map", "--start", "1,1", "--goal", "2,2", "--out", "plan_out"}, dir,
                 {"huge.map", "line 3", "16384x16384", "over the limit of 4194304 cells"});
}

TEST(Promise, Item06_SceneGridResolutionIsBoundedBeforeAllocating) {
  const ScratchDir scratch("item06_grid");
  const fs::path& dir = scratch.path();
  for (const char* resolution : {"1e-4", "1e-6", "0", "-0.02", "nan", "inf"}) {
    ExpectBadInput({"scene", "grid", kScene, "--resolution", resolution, "--out", "g.png"}, dir,
                   {"--resolution", "at least 0.001"});
  }
  // A large room at a resolution above the minimum: refused from the room's size alone.
  std::ofstream(dir / "hall.yaml") << "name: hall\nroom:\n  size_m: [20.0, 20.0]\n"
                                      "robot:\n  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0}\n"
                                      "goal: {x_m: 1.0, y_m: 0.0}\n";
  ExpectBadInput(
      {"scene", "grid", "hall.yaml", "--resolution", "0.002", "--out", "g.png"}, dir,
      {"hall.yaml", "10000 x 10000", "over the limit of 67108864 cells", "at least 0.0025 m"});
  // The resolution the message suggests, and the default one, make the grid: complete results.
  const std::pair<std::string, cv::Size> made[] = {{"hall.yaml", cv::Size(8000, 8000)},
                                                   {kScene, cv::Size(350, 250)}};
  for (const auto& [scene, size] : made) {
    const std::string resolution = scene == "hall.yaml" ? "0.0025" : "0.02";
    const ProcessEnd ok =
        RunFbnLimited({"scene", "grid", scene, "--resolution", resolution, "--out", "g.png"},
                      kPromiseTime_s, dir);
    EXPECT_EQ(ok.exit_code, kExitOk) << ok.Describe();
    EXPECT_LT(ok.peak_rss_MB, kPromiseMemory_MB) << ok.Describe();
    EXPECT_EQ(cv::imread((dir / "g.png").string(), cv::IMREAD_UNCHANGED).size(), size) << scene;
  }
}

TEST(Promise, Item07_FifoInputsAreRefusedWithoutBlocking) {
  const ScratchDir scratch("item07");
  const fs::path& dir = scratch.path();
  MakeFifo(dir / "fifo");
  WriteGoodPng(dir / "good.png");
  WriteGoodPng(dir / "good2.png");
  WriteFlo(dir / "b.flo", 1, 1, true);
  WriteMotionJson(dir / "motion.json");
  WritePoseJson(dir / "pose.json");
  const std::vector<std::string> named = {"fifo", "is a FIFO (named pipe), not a regular file"};
  ExpectBadInput({"flow-eval", "fifo", "b.flo"}, dir, named);
  ExpectBadInput({"flow-eval", "b.flo", "fifo"}, dir, named);
  ExpectBadInput({"flow", "fifo", "good.png", "--no-prior", "--out", "f.flo"}, dir, named);
  ExpectBadInput({"flow", "good.png", "fifo", "--no-prior", "--out", "f.flo"}, dir, named);
  ExpectBadInput({"flow", "good.png", "good2.png", "--motion-json", "fifo", "--camera", "pose.json",
                  "--out", "f.flo"},
                 dir, named);
  ExpectBadInput({"flow", "good.png", "good2.png", "--motion-json", "motion.json", "--camera",
                  "fifo", "--out", "f.flo"},
                 dir, named);
  ExpectBadInput({"scene", "check", "fifo"}, dir, named);
  ExpectBadInput({"plan", "fifo", "--start", "1,1", "--goal", "2,2", "--out", "plan_out"}, dir,
                 named);
}

TEST(Promise, Item11_PngHeaderOver2To30PixelsIsBadInputNotAnAssertion) {
  const ScratchDir scratch("item11_png");
  const fs::path& dir = scratch.path();
  WritePngBomb(dir / "giant.png", 70000);  // 4.9e9 pixels, past OpenCV's own 2^30 limit
  WriteGoodPng(dir / "good.png");
  const std::vector<std::string> named = {"giant.png", "70000x70000 PNG", "over the limit of"};
  ExpectBadInput({"plan", "giant.png", "--start", "1,1", "--goal", "2,2", "--out", "plan_out"}, dir,
                 named);
  ExpectBadInput({"flow", "giant.png", "good.png", "--no-prior", "--out", "f.flo"}, dir, named);
}

TEST(Promise, Item11_FloDeclaringHugeSizeIsBadInputUnderAnAddressSpaceLimit) {
  const ScratchDir scratch("item11_flo");
  const fs::path& dir = scratch.path();
  WriteFlo(dir / "bomb.flo", 32768, 32768, false);
  WriteFlo(dir / "small.flo", 2, 2, true);
  const std::vector<std::string> named = {"bomb.flo", "32768x32768"};
  ExpectBadInput({"flow-eval", "bomb.flo", "small.flo"}, dir, named);
  // A size the pixel limit admits, in a file too short for it.
  WriteFlo(dir / "short.flo", 4096, 4096, false);
  ExpectBadInput({"flow-eval", "short.flo", "small.flo"}, dir,
                 {"short.flo", "declares 4096x4096 (134217740 bytes) but the file has 12 bytes"});
#ifdef FBN_TEST_SANITIZED
  GTEST_SKIP() << "the 8 GiB address-space limit (ulimit -v) is not checked under ASan, which "
                  "reserves terabytes of shadow address space";
#else
  ExpectBadInput({"flow-eval", "bomb.flo", "small.flo"}, dir, named, kReproducerAddressSpace_bytes);
#endif
}

TEST(Promise, Item14_PlanSaysWhatANonFileInputIs) {
  const ScratchDir scratch("item14_plan");
  const fs::path& dir = scratch.path();
  fs::create_directory(dir / "folder.map");
  MakeFifo(dir / "fifo.png");
  const std::pair<std::string, std::string> cases[] = {
      {"folder.map", "folder.map: is a folder, not a file"},
      {"/dev/zero", "/dev/zero: is a character device, not a regular file"},
      {"fifo.png", "fifo.png: is a FIFO (named pipe), not a regular file"},
      {"missing.png", "missing.png: no such file"},
  };
  for (const auto& [map, message] : cases) {
    ExpectBadInput({"plan", map, "--start", "1,1", "--goal", "2,2", "--out", "plan_out"}, dir,
                   {message});
  }
}

TEST(Promise, Item14_MapWithHeightTwiceSaysSo) {
  const ScratchDir scratch("item14_map");
  const fs::path& dir = scratch.path();
  std::ofstream(dir / "twice.map") << "type octile\nheight 4\nheight 4\nwidth 4\nmap\n"
                                      "....\n....\n....\n....\n";
  ExpectBadInput({"plan", "twice.map", "--start", "1,1", "--goal", "2,2", "--out", "plan_out"}, dir,
                 {"twice.map: line 3: \"height\" given twice (first on line 2)"});
}

}  // namespace
