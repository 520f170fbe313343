#pragma once
/// @file
/// A real camera behind the HAL's Camera: OpenCV VideoCapture on a V4L2 device (the WAT-902A
/// through a frame grabber) or on a video file (a recorded run).
///
/// Frames come out as the HAL wants them: 8-bit grey (colour sources are converted) at the
/// camera model's size. A source of another size with the same aspect ratio (within
/// kAspectTolerance) is resized to it (cv::INTER_AREA); one with another aspect ratio is a
/// kDevice error on every Grab, since the model's intrinsics would not hold.
///
/// Timestamps: a file's frame n is at n / fps seconds (the file's own timeline; position in
/// milliseconds when the container gives no frame rate); a device's frames carry steady_clock
/// seconds since the camera was opened.
///
/// Failure is typed, never thrown: a file or device that cannot be opened makes every Grab
/// return kDisconnected naming it (status() says so from the start); the end of a file is
/// kDisconnected "end of video"; a device that stops delivering is kDisconnected too.
///
/// Not thread-safe: one caller at a time.

#include <chrono>
#include <memory>
#include <string>

#include "nav/calibration.h"
#include "robot/hal/hal.h"

namespace fbn::robot {

/// Where the frames come from.
struct VideoSource {
  enum class Kind { kFile, kV4l2 };
  Kind kind = Kind::kFile;
  std::string target;  ///< the file's path, or the device (/dev/videoN or its index N)
};

/// Parses "video:PATH" or "v4l2:DEVICE" (DEVICE a path such as /dev/video0 or an index such
/// as 0). Throws std::invalid_argument naming the spec and the accepted forms otherwise.
VideoSource ParseVideoSource(const std::string& spec);

struct VideoCameraOptions {
  /// The pinhole model (eq. 2.1) the frames follow: by default the WAT-902A at 320 × 240.
  nav::PinholeCamera model = nav::PinholeCamera::Wat902a();
};

/// Relative difference of aspect ratios up to which a source is resized to the model.
inline constexpr double kAspectTolerance = 0.01;

class VideoCamera final : public Camera {
 public:
  /// Opens the source at once. A missing file or device is not an exception: status() and every
  /// Grab say what went wrong.
  explicit VideoCamera(const VideoSource& source, const VideoCameraOptions& options = {});
  ~VideoCamera() override;
  VideoCamera(const VideoCamera&) = delete;
  VideoCamera& operator=(const VideoCamera&) = delete;

  GrabResult Grab() override;
  const nav::PinholeCamera& model() const override;
  /// kSystem for a device (frames stamped with the system clock as they are read), kMedia for a
  /// file (frame n at n / fps, its own timeline).
  HalClock clock() const override;

  /// Ok once the source is open; otherwise why it is not.
  const HalStatus& status() const;
  /// Frames delivered so far.
  int frames_grabbed() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot
