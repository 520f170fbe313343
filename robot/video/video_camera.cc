#include "robot/video/video_camera.h"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace fbn::robot {
namespace {

constexpr std::string_view kFilePrefix = "video:";
constexpr std::string_view kV4l2Prefix = "v4l2:";
constexpr double kMsPerSecond = 1000.0;

bool AllDigits(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (std::isdigit(static_cast<unsigned char>(c)) == 0) return false;
  }
  return true;
}

std::string Describe(const VideoSource& source) {
  return (source.kind == VideoSource::Kind::kFile ? "video file " : "V4L2 device ") + source.target;
}

}  // namespace

VideoSource ParseVideoSource(const std::string& spec) {
  for (auto [prefix, kind] : {std::pair{kFilePrefix, VideoSource::Kind::kFile},
                              std::pair{kV4l2Prefix, VideoSource::Kind::kV4l2}}) {
    if (spec.starts_with(prefix) && spec.size() > prefix.size()) {
      return {kind, spec.substr(prefix.size())};
    }
  }
  throw std::invalid_argument("camera source '" + spec +
                              "': expected video:PATH or v4l2:DEVICE (/dev/videoN or N)");
}

struct VideoCamera::Impl {
  Impl(const VideoSource& src, const VideoCameraOptions& opts) : source(src), model(opts.model) {
    Open();
  }

  void Open() {
    bool opened = false;
    try {
      if (source.kind == VideoSource::Kind::kFile) {
        if (!std::filesystem::is_regular_file(source.target)) {
          status = {HalError::kDisconnected, Describe(source) + ": no such file"};
          return;
        }
        // FFmpeg where OpenCV has it, else OpenCV's own MJPEG reader (.avi MJPG).
        opened = capture.open(source.target, cv::CAP_FFMPEG) ||
                 capture.open(source.target, cv::CAP_OPENCV_MJPEG);
      } else if (AllDigits(source.target)) {
        opened = capture.open(std::stoi(source.target), cv::CAP_V4L2);
      } else {
        if (!std::filesystem::exists(source.target)) {
          status = {HalError::kDisconnected, Describe(source) + ": no such device"};
          return;
        }
        opened = capture.open(source.target, cv::CAP_V4L2);
      }
    } catch (const cv::Exception& e) {
      status = {HalError::kDevice, Describe(source) + ": " + e.what()};
      return;
    }
    if (!opened) {
      status = {HalError::kDisconnected, Describe(source) + ": OpenCV cannot open it"};
      return;
    }
    fps = source.kind == VideoSource::Kind::kFile ? capture.get(cv::CAP_PROP_FPS) : 0.0;
    status = {};
  }

  double Timestamp_s() const {
    if (source.kind == VideoSource::Kind::kV4l2) return SystemClockNow_s();
    if (std::isfinite(fps) && fps > 0.0) return frames / fps;
    return capture.get(cv::CAP_PROP_POS_MSEC) / kMsPerSecond;
  }

  /// The frame as the model wants it: grey, the model's size.
  HalStatus Conform(const cv::Mat& raw, cv::Mat* out) const {
    cv::Mat grey;
    if (raw.channels() == 3) {
      cv::cvtColor(raw, grey, cv::COLOR_BGR2GRAY);
    } else if (raw.channels() == 4) {
      cv::cvtColor(raw, grey, cv::COLOR_BGRA2GRAY);
    } else {
      grey = raw;
    }
    if (grey.depth() != CV_8U) {
      return {HalError::kDevice, Describe(source) + ": frames are not 8-bit"};
    }
    const cv::Size size(model.width_px(), model.height_px());
    if (grey.size() == size) {
      *out = grey.clone();
      return {};
    }
    const double aspect_source = static_cast<double>(grey.cols) / grey.rows;
    const double aspect_model = static_cast<double>(size.width) / size.height;
    if (std::abs(aspect_source / aspect_model - 1.0) > kAspectTolerance) {
      return {HalError::kDevice,
              Describe(source) + ": frames are " + std::to_string(grey.cols) + "x" +
                  std::to_string(grey.rows) + ", another aspect ratio than the camera model's " +
                  std::to_string(size.width) + "x" + std::to_string(size.height)};
    }
    cv::resize(grey, *out, size, 0.0, 0.0, cv::INTER_AREA);
    return {};
  }

  GrabResult Grab() {
    GrabResult result;
    if (!status.ok()) {
      result.status = status;
      return result;
    }
    const double timestamp_s = Timestamp_s();
    cv::Mat raw;
    bool got = false;
    try {
      got = capture.read(raw);
    } catch (const cv::Exception& e) {
      result.status = {HalError::kDevice, Describe(source) + ": " + e.what()};
      return result;
    }
    if (!got || raw.empty()) {
      result.status = {
          HalError::kDisconnected,
          source.kind == VideoSource::Kind::kFile
              ? Describe(source) + ": end of video after " + std::to_string(frames) + " frames"
              : Describe(source) + ": no frame (unplugged or stopped?)"};
      return result;
    }
    result.status = Conform(raw, &result.frame.image);
    if (!result.status.ok()) {
      result.frame.image.release();
      return result;
    }
    result.frame.timestamp_s = timestamp_s;
    ++frames;
    return result;
  }

  VideoSource source;
  nav::PinholeCamera model;
  cv::VideoCapture capture;
  HalStatus status{HalError::kDisconnected, "not opened yet"};
  double fps = 0.0;
  int frames = 0;
};

VideoCamera::VideoCamera(const VideoSource& source, const VideoCameraOptions& options)
    : impl_(std::make_unique<Impl>(source, options)) {}
VideoCamera::~VideoCamera() = default;
GrabResult VideoCamera::Grab() { return impl_->Grab(); }
const nav::PinholeCamera& VideoCamera::model() const { return impl_->model; }
HalClock VideoCamera::clock() const {
  return impl_->source.kind == VideoSource::Kind::kV4l2 ? HalClock::kSystem : HalClock::kMedia;
}
const HalStatus& VideoCamera::status() const { return impl_->status; }
int VideoCamera::frames_grabbed() const { return impl_->frames; }

}  // namespace fbn::robot
