#pragma once
/// @file
/// A camera served by a CameraServer, behind the HAL's Camera: the `remote:tcp://HOST:PORT`
/// camera source (docs/remote.md).
///
/// The constructor connects and says hello, waiting up to LinkOptions::connect_timeout_s (3 s):
/// the hello brings the camera model and the clock, which model() and clock() answer from then
/// on. Nobody answering is not an exception: status() says so ("tcp://127.0.0.1:5599: no camera
/// server answered within 3 s", kDisconnected), and so does a server of another protocol version
/// (kProtocol, naming both versions).
///
/// Grab() asks for one frame and waits up to reply_timeout_s (1 s); every failure is a typed
/// status naming the endpoint: a server that does not answer is kDisconnected, a malformed
/// reply or a frame not of the hello's model kProtocol, the served camera's own trouble its
/// error. After a link failure the next Grab says hello again (on a fresh socket) and resumes
/// when the server is back — with the same model, or it is a kProtocol error.
///
/// Not thread-safe: one caller at a time.

#include <memory>

#include "nav/calibration.h"
#include "robot/hal/hal.h"
#include "robot/remote/endpoint.h"
#include "robot/remote/link_options.h"

namespace fbn::robot::remote {

class RemoteCamera final : public Camera {
 public:
  /// Throws std::invalid_argument for options ValidateLinkOptions rejects; never for the link.
  explicit RemoteCamera(const Endpoint& server, const LinkOptions& options = {});
  ~RemoteCamera() override;
  RemoteCamera(const RemoteCamera&) = delete;
  RemoteCamera& operator=(const RemoteCamera&) = delete;

  GrabResult Grab() override;
  /// The server's model from the hello. Until a hello succeeded (status() not ok since the
  /// constructor) it is the WAT-902A at 320 × 240, a placeholder no frame follows.
  const nav::PinholeCamera& model() const override;
  /// The server's clock from the hello (kSystem until a hello succeeded).
  HalClock clock() const override;

  /// Ok after the last hello or grab succeeded; otherwise why not.
  const HalStatus& status() const;
  const Endpoint& endpoint() const;
  /// Frames received so far.
  int frames_received() const;
  ChannelCounters counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot::remote
