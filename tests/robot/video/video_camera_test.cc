// The real-camera backend on a real video file: frames written with OpenCV's own MJPEG writer
// (no FFmpeg needed) come back through the HAL's Camera interface grey, at the camera model's
// size, in order, with the file's timestamps; a missing file or device is a typed error.
#include "robot/video/video_camera.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace fbn::robot {
namespace {

constexpr double kFps = 25.0;
constexpr int kFrameCount = 12;
/// MJPEG is lossy: mean absolute grey-level difference allowed between a frame written and
/// the frame read back (the default writer quality on these smooth patterns gives about 0.2).
constexpr double kMaxMjpegError_grey = 4.0;
constexpr double kTimestampTolerance_s = 1e-9;

/// Frame n: a smooth diagonal gradient with a bright disc that moves with n, so frames differ.
cv::Mat SyntheticFrame(int n, cv::Size size) {
  cv::Mat frame(size, CV_8UC1);
  for (int r = 0; r < size.height; ++r) {
    for (int c = 0; c < size.width; ++c) {
      frame.at<std::uint8_t>(r, c) =
          static_cast<std::uint8_t>(40 + (100 * (r + c)) / (size.width + size.height));
    }
  }
  const cv::Point centre(size.width / 8 + n * size.width / (2 * kFrameCount), size.height / 2);
  cv::circle(frame, centre, size.height / 6, cv::Scalar(230), cv::FILLED, cv::LINE_AA);
  return frame;
}

std::filesystem::path TempVideo(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("fbn_video_" + std::to_string(::getpid()) + "_" + name + ".avi");
}

/// Writes the synthetic frames with OpenCV's built-in MJPEG writer (CAP_OPENCV_MJPEG), as BGR:
/// the 4.6 writer's single-channel mode (isColor false) writes JPEGs that neither FFmpeg nor
/// OpenCV's own reader decodes (mean error ~100 grey levels), so the grey frames go in as colour.
std::vector<cv::Mat> WriteVideo(const std::filesystem::path& path, cv::Size size) {
  cv::VideoWriter writer(path.string(), cv::CAP_OPENCV_MJPEG,
                         cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), kFps, size, true);
  EXPECT_TRUE(writer.isOpened()) << "OpenCV's MJPEG writer cannot write " << path;
  std::vector<cv::Mat> frames;
  for (int n = 0; n < kFrameCount; ++n) {
    frames.push_back(SyntheticFrame(n, size));
    cv::Mat bgr;
    cv::cvtColor(frames.back(), bgr, cv::COLOR_GRAY2BGR);
    writer.write(bgr);
  }
  writer.release();
  return frames;
}

double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  return cv::mean(diff)[0];
}

/// Reads every frame through the Camera interface and checks it against `expected` (already
/// at the model's size); returns the status that ended the stream.
HalStatus ExpectFramesMatch(Camera& camera, const std::vector<cv::Mat>& expected) {
  for (int n = 0; n < static_cast<int>(expected.size()); ++n) {
    const GrabResult grab = camera.Grab();
    EXPECT_TRUE(grab.status.ok()) << "frame " << n << ": " << grab.status.message;
    if (!grab.status.ok()) return grab.status;
    const cv::Mat& image = grab.frame.image;
    EXPECT_EQ(image.type(), CV_8UC1);
    EXPECT_EQ(image.cols, camera.model().width_px());
    EXPECT_EQ(image.rows, camera.model().height_px());
    EXPECT_NEAR(grab.frame.timestamp_s, n / kFps, kTimestampTolerance_s) << "frame " << n;
    const double own = MeanAbsDiff(image, expected[static_cast<std::size_t>(n)]);
    EXPECT_LE(own, kMaxMjpegError_grey) << "frame " << n;
    for (int m = 0; m < static_cast<int>(expected.size()); ++m) {
      if (m == n) continue;
      EXPECT_GT(MeanAbsDiff(image, expected[static_cast<std::size_t>(m)]), own)
          << "frame " << n << " read back looks more like frame " << m;
    }
  }
  return camera.Grab().status;
}

TEST(VideoCamera, FramesOfAVideoFileComeBackInOrderWithTheirTimestamps) {
  const std::filesystem::path path = TempVideo("grey");
  const std::vector<cv::Mat> written = WriteVideo(path, {320, 240});
  VideoCamera video(ParseVideoSource("video:" + path.string()));
  ASSERT_TRUE(video.status().ok()) << video.status().message;
  Camera& camera = video;
  EXPECT_EQ(camera.model().width_px(), 320);
  EXPECT_EQ(camera.model().alpha_x_px(), nav::PinholeCamera::Wat902a().alpha_x_px())
      << "the default model is the WAT-902A";
  const HalStatus end = ExpectFramesMatch(camera, written);
  EXPECT_EQ(end.error, HalError::kDisconnected);
  EXPECT_NE(end.message.find("end of video after 12 frames"), std::string::npos) << end.message;
  EXPECT_EQ(video.frames_grabbed(), kFrameCount);
  EXPECT_EQ(camera.Grab().status.error, HalError::kDisconnected) << "and stays at the end";
  std::filesystem::remove(path);
}

TEST(VideoCamera, ColourFramesOfAnotherSizeComeOutGreyAtTheModelsSize) {
  const std::filesystem::path path = TempVideo("colour");
  const std::vector<cv::Mat> written = WriteVideo(path, {640, 480});
  std::vector<cv::Mat> expected;
  for (const cv::Mat& frame : written) {
    cv::Mat small;
    cv::resize(frame, small, {320, 240}, 0.0, 0.0, cv::INTER_AREA);
    expected.push_back(small);
  }
  VideoCamera video({VideoSource::Kind::kFile, path.string()});
  ASSERT_TRUE(video.status().ok()) << video.status().message;
  EXPECT_EQ(ExpectFramesMatch(video, expected).error, HalError::kDisconnected);
  std::filesystem::remove(path);
}

TEST(VideoCamera, FramesFollowTheModelsSize) {
  // The WAT-902A at 160 x 120, as a scene's camera block or --camera-model names it.
  const VideoCameraOptions options{nav::PinholeCamera::FromModelName("WAT-902A", 160, 120)};
  EXPECT_EQ(options.model.width_px(), 160);
  EXPECT_DOUBLE_EQ(options.model.hfov_rad(), nav::PinholeCamera::Wat902a().hfov_rad());
  const std::filesystem::path path = TempVideo("small");
  const std::vector<cv::Mat> written = WriteVideo(path, {320, 240});
  VideoCamera video({VideoSource::Kind::kFile, path.string()}, options);
  const GrabResult grab = video.Grab();
  ASSERT_TRUE(grab.status.ok()) << grab.status.message;
  EXPECT_EQ(grab.frame.image.size(), cv::Size(160, 120));
  std::filesystem::remove(path);
}

TEST(VideoCamera, AnotherAspectRatioIsADeviceErrorNamingBothSizes) {
  const std::filesystem::path path = TempVideo("wide");
  WriteVideo(path, {400, 240});
  VideoCamera video({VideoSource::Kind::kFile, path.string()});
  ASSERT_TRUE(video.status().ok()) << video.status().message;
  const GrabResult grab = video.Grab();
  EXPECT_EQ(grab.status.error, HalError::kDevice);
  EXPECT_NE(grab.status.message.find("400x240"), std::string::npos) << grab.status.message;
  EXPECT_NE(grab.status.message.find("320x240"), std::string::npos) << grab.status.message;
  EXPECT_TRUE(grab.frame.image.empty());
  std::filesystem::remove(path);
}

TEST(VideoCamera, MissingFileOrDeviceIsATypedErrorNamingIt) {
  const std::string missing = "/nonexistent/run.avi";
  VideoCamera file(ParseVideoSource("video:" + missing));
  EXPECT_EQ(file.status().error, HalError::kDisconnected);
  const GrabResult grab = file.Grab();
  EXPECT_EQ(grab.status.error, HalError::kDisconnected);
  EXPECT_NE(grab.status.message.find("video file " + missing + ": no such file"), std::string::npos)
      << grab.status.message;
  EXPECT_TRUE(grab.frame.image.empty());

  VideoCamera device(ParseVideoSource("v4l2:/dev/video-fbn-none"));
  EXPECT_EQ(device.Grab().status.error, HalError::kDisconnected);
  EXPECT_NE(device.status().message.find("V4L2 device /dev/video-fbn-none: no such device"),
            std::string::npos)
      << device.status().message;

  const std::filesystem::path not_video = TempVideo("text");
  std::ofstream(not_video) << "not a video\n";
  VideoCamera text({VideoSource::Kind::kFile, not_video.string()});
  EXPECT_EQ(text.Grab().status.error, HalError::kDisconnected) << text.status().message;
  EXPECT_NE(text.status().message.find("cannot open"), std::string::npos) << text.status().message;
  std::filesystem::remove(not_video);
}

TEST(VideoSource, SpecsAreParsedAndBadOnesNamed) {
  const VideoSource file = ParseVideoSource("video:/tmp/a.avi");
  EXPECT_EQ(file.kind, VideoSource::Kind::kFile);
  EXPECT_EQ(file.target, "/tmp/a.avi");
  const VideoSource device = ParseVideoSource("v4l2:0");
  EXPECT_EQ(device.kind, VideoSource::Kind::kV4l2);
  EXPECT_EQ(device.target, "0");
  for (const std::string bad : {"", "video:", "usb:/dev/video0", "/dev/video0"}) {
    try {
      ParseVideoSource(bad);
      ADD_FAILURE() << "'" << bad << "' must be refused";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + bad + "'"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("video:PATH or v4l2:DEVICE"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace fbn::robot
