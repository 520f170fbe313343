#include "nav/flow_io.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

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
