#pragma once
/// @file
/// The image acquisition daemon's core: any Camera served on a bind endpoint (docs/remote.md).
///
/// The server captures on request: a GrabRequest makes it call Camera::Grab() and answer with
/// that frame, its timestamp, size and camera model — deterministic for the simulator, whose
/// frames are rendered when grabbed. Frames are never queued: when several grab requests from
/// one client are waiting (a consumer that timed out and asked again), only the newest is
/// served and the older ones are dropped unanswered (counted as superseded), so a slow consumer
/// always gets a frame captured after its latest request, never a backlog.
///
/// A hello from a camera client gets the model and the clock. Malformed requests and requests of
/// another protocol version get an ErrorReply and a log line; the server goes on serving.
/// Single-threaded: the camera is called only from the thread that serves.

#include <atomic>
#include <memory>

#include "robot/hal/hal.h"
#include "robot/remote/endpoint.h"
#include "robot/remote/link_options.h"
#include "robot/remote/link_server.h"

namespace fbn::robot::remote {

struct CameraServerOptions {
  double poll_period_s = kDefaultPollPeriod_s;  ///< Serve's idle wake-up
  LinkLog log;                                  ///< one line per event
};

/// What a camera server counted.
struct CameraServerCounters {
  int hellos = 0;
  int grab_requests = 0;
  int frames_sent = 0;    ///< grabs answered with a frame
  int grab_failures = 0;  ///< grabs answered with the camera's error (or a frame not of its model)
  int superseded = 0;     ///< grab requests dropped for a newer one of the same client
  int malformed = 0;
  int wrong_version = 0;
  int refused = 0;  ///< requests a camera server does not serve (robot commands, robot hellos)
};

class CameraServer final : public LinkServer {
 public:
  /// Binds at once (port 0: any free port, see endpoint()). Throws std::runtime_error naming the
  /// endpoint when it cannot bind. `camera` must outlive the server.
  CameraServer(Camera& camera, const Endpoint& bind, const CameraServerOptions& options = {});
  ~CameraServer() override;
  CameraServer(const CameraServer&) = delete;
  CameraServer& operator=(const CameraServer&) = delete;

  /// Serves until `stop` is set (ServeUntil with this server alone).
  void Serve(const std::atomic<bool>& stop);
  /// A snapshot; safe to call from any thread while another serves.
  CameraServerCounters counters() const;

  const Endpoint& endpoint() const override;
  void HandlePending() override;
  void* poll_handle() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot::remote
