#include "nav/flow_io.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/video/tracking.hpp>

#include "nav/flow_color.h"

namespace fbn::nav {
namespace {

namespace fs = std::filesystem;

fs::path TempPath(const std::string& name) {
  return fs::temp_directory_path() / ("fbn_flow_io_test_" + std::to_string(::getpid()) + name);
}

cv::Mat SampleFlow() {
  cv::Mat flow(7, 11, CV_32FC2);
  for (int l = 0; l < flow.rows; ++l) {
    for (int k = 0; k < flow.cols; ++k) flow.at<cv::Vec2f>(l, k) = cv::Vec2f(0.25f * k, -0.5f * l);
  }
  flow.at<cv::Vec2f>(3, 4) =
      cv::Vec2f(std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::quiet_NaN());
  return flow;
}

TEST(FlowIo, RoundTripsAndMarksUnknown) {
  const fs::path path = TempPath("a.flo");
  const cv::Mat flow = SampleFlow();
  WriteFlo(path, flow);
  EXPECT_EQ(fs::file_size(path), 12u + 7u * 11u * 8u);
  const cv::Mat back = ReadFlo(path);
  ASSERT_EQ(back.size(), flow.size());
  EXPECT_TRUE(std::isnan(back.at<cv::Vec2f>(3, 4)[0]));
  EXPECT_EQ(back.at<cv::Vec2f>(6, 10), flow.at<cv::Vec2f>(6, 10));
  // OpenCV reads the same bytes: unknown comes back as our kFloUnknown marker.
  const cv::Mat cv_flow = cv::readOpticalFlow(path.string());
  ASSERT_EQ(cv_flow.size(), flow.size());
  EXPECT_EQ(cv_flow.at<cv::Vec2f>(2, 5), flow.at<cv::Vec2f>(2, 5));
  EXPECT_GT(std::abs(cv_flow.at<cv::Vec2f>(3, 4)[0]), kFloUnknownThreshold);
  fs::remove(path);
}

TEST(FlowIo, RejectsBadFilesWithTheirPath) {
  const fs::path path = TempPath("bad.flo");
  { std::ofstream(path) << "not a flow file at all"; }
  try {
    ReadFlo(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("tag"), std::string::npos);
  }
  EXPECT_THROW(ReadFlo(TempPath("missing.flo")), std::runtime_error);
  fs::remove(path);
}

/// The message ReadFlo throws for `path` ("" if it reads).
std::string ReadFloError(const fs::path& path) {
  try {
    ReadFlo(path);
    return "";
  } catch (const std::runtime_error& e) {
    return e.what();
  }
}

/// A .flo header: the tag, then the width and height it declares.
std::string FloHeader(std::int32_t width, std::int32_t height) {
  constexpr float kTag = 202021.25f;
  std::string bytes(kFloHeaderBytes, '\0');
  std::memcpy(bytes.data(), &kTag, sizeof kTag);
  std::memcpy(bytes.data() + 4, &width, sizeof width);
  std::memcpy(bytes.data() + 8, &height, sizeof height);
  return bytes;
}

TEST(FlowIo, FileSizeMustMatchTheHeaderBeforeAllocating) {
  const fs::path path = TempPath("bomb.flo");
  // 12 bytes declaring 32768 x 32768 (8 GiB of flow): refused from the file's size.
  std::ofstream(path, std::ios::binary) << FloHeader(32768, 32768);
  EXPECT_NE(ReadFloError(path).find(path.string() +
                                    ": bad .flo size 32768x32768 (width and height positive, at "
                                    "most 16777216 pixels)"),
            std::string::npos)
      << ReadFloError(path);
  std::ofstream(path, std::ios::binary) << FloHeader(4096, 4096);
  EXPECT_NE(
      ReadFloError(path).find("declares 4096x4096 (134217740 bytes) but the file has 12 bytes"),
      std::string::npos)
      << ReadFloError(path);
  // One pixel too many or too few.
  std::ofstream(path, std::ios::binary) << FloHeader(2, 1) << std::string(3 * 8, '\0');
  EXPECT_NE(ReadFloError(path).find("(28 bytes) but the file has 36 bytes"), std::string::npos);
  std::ofstream(path, std::ios::binary) << FloHeader(2, 1) << std::string(8, '\0');
  EXPECT_NE(ReadFloError(path).find("(28 bytes) but the file has 20 bytes"), std::string::npos);
  std::ofstream(path, std::ios::binary) << FloHeader(2, 1).substr(0, 10);
  EXPECT_NE(ReadFloError(path).find("too short for a .flo header"), std::string::npos);
  std::ofstream(path, std::ios::binary) << FloHeader(-2, 1);
  EXPECT_NE(ReadFloError(path).find("bad .flo size -2x1"), std::string::npos);
  std::ofstream(path, std::ios::binary) << FloHeader(2, 1) << std::string(2 * 8, '\0');
  EXPECT_EQ(ReadFloError(path), "");
  fs::remove(path);
}

TEST(FlowIo, RefusesWhatIsNotARegularFileWithoutBlocking) {
  const fs::path fifo = TempPath("fifo.flo");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(ReadFloError(fifo), fifo.string() + ": is a FIFO (named pipe), not a regular file");
  fs::remove(fifo);
  EXPECT_EQ(ReadFloError(fs::temp_directory_path()),
            fs::temp_directory_path().string() + ": is a folder, not a file");
  EXPECT_EQ(ReadFloError("/dev/zero"), "/dev/zero: is a character device, not a regular file");
}

TEST(FlowColor, EncodesDirectionAndBlacksOutUnknown) {
  const cv::Mat img = FlowToColor(SampleFlow());
  ASSERT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(img.at<cv::Vec3b>(3, 4), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 255, 255));  // zero flow is white
  // In the Middlebury code, full-length flow to the right (+u) is saturated red.
  cv::Mat right(1, 1, CV_32FC2, cv::Scalar(1.0f, 0.0f));
  const cv::Vec3b px = FlowToColor(right, 1.0).at<cv::Vec3b>(0, 0);  // BGR
  EXPECT_EQ(px[2], 255);
  EXPECT_LT(px[1], 40);
}

}  // namespace
}  // namespace fbn::nav
