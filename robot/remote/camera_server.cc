#include "robot/remote/camera_server.h"

#include <map>
#include <string>
#include <vector>

#include "robot/remote/link_codec.h"
#include "robot/remote/link_socket.h"

namespace fbn::robot::remote {
namespace {

constexpr const char* kName = "camera server";

std::string SizeText(int width_px, int height_px) {
  return std::to_string(width_px) + " × " + std::to_string(height_px);
}

/// Why a frame the camera gave does not follow the HAL's contract (CV_8UC1 of the model's
/// size), or empty.
std::string FrameProblem(const cv::Mat& image, const nav::PinholeCamera& model) {
  if (image.empty()) return "the camera gave an empty image";
  if (image.type() != CV_8UC1) {
    return "the camera gave a " + std::to_string(image.channels()) + "-channel image of depth " +
           std::to_string(image.depth()) + ", not 8-bit grey";
  }
  if (image.cols != model.width_px() || image.rows != model.height_px()) {
    return "the camera gave a " + SizeText(image.cols, image.rows) + " image, its model is " +
           SizeText(model.width_px(), model.height_px());
  }
  return {};
}

}  // namespace

struct CameraServer::Impl {
  Impl(Camera& c, const Endpoint& bind, const CameraServerOptions& o)
      : camera(c),
        options(o),
        socket(context, zmq::socket_type::router, bind, kMaxRequestBytes),
        who(std::string(kName) + " " + socket.endpoint().ToString()) {}

  void Log(const std::string& line) const {
    if (options.log) options.log(line);
  }

  void Handle(const ServerRequest& request);
  void HandleHello(const ServerRequest& request, const Hello& hello);
  void Serve(const ServerRequest& request);
  void HandleAll();

  Camera& camera;
  CameraServerOptions options;
  zmq::context_t context;
  ServerSocket socket;
  std::string who;
  std::uint64_t frames_grabbed = 0;
  struct {
    std::atomic<int> hellos{0}, grab_requests{0}, frames_sent{0}, grab_failures{0}, superseded{0},
        malformed{0}, wrong_version{0}, refused{0};
  } count;
};

void CameraServer::Impl::HandleHello(const ServerRequest& request, const Hello& hello) {
  ++count.hellos;
  if (hello.role != Role::kCamera) {
    ++count.refused;
    Log(who + ": refused a hello from a robot client");
    Reply(socket, request,
          ErrorReply{{HalError::kProtocol, std::string(kName) + ": serves a camera, not a robot"}});
    return;
  }
  Reply(socket, request, HelloReply{Role::kCamera, camera.clock(), camera.model(), std::nullopt});
}

void CameraServer::Impl::Serve(const ServerRequest& request) {
  Frame frame;
  frame.sequence = frames_grabbed++;
  GrabResult grab = camera.Grab();
  const std::string problem =
      grab.status.ok() ? FrameProblem(grab.frame.image, camera.model()) : std::string();
  if (!grab.status.ok() || !problem.empty()) {
    ++count.grab_failures;
    const std::string detail = grab.status.ok() ? problem : grab.status.message;
    frame.status = {grab.status.ok() ? HalError::kDevice : grab.status.error,
                    std::string(kName) + ": " + detail};
    Log(who + ": grab failed: " + detail);
  } else {
    ++count.frames_sent;
    frame.frame = std::move(grab.frame);
    frame.model = camera.model();
  }
  Reply(socket, request, frame);
}

void CameraServer::Impl::Handle(const ServerRequest& request) {
  const LinkBody& body = request.decoded.message.body;
  if (const auto* hello = std::get_if<Hello>(&body)) return HandleHello(request, *hello);
  if (std::holds_alternative<GrabRequest>(body)) return Serve(request);
  if (std::holds_alternative<Heartbeat>(body)) return;  // one way; a camera needs none
  ++count.refused;
  Log(who + ": refused a request a camera server does not serve");
  Reply(
      socket, request,
      ErrorReply{{HalError::kProtocol, std::string(kName) + ": serves frames only (hello, grab)"}});
}

void CameraServer::Impl::HandleAll() {
  std::vector<ServerRequest> pending;
  while (pending.size() < static_cast<std::size_t>(kMaxRequestsPerRound)) {
    std::optional<RoutedMessage> routed = socket.TryReceive();
    if (!routed) break;
    ServerRequest request{std::move(*routed), {}};
    request.decoded = DecodeMessage(request.routed.payload);
    pending.push_back(std::move(request));
  }
  // The newest grab of each client; older ones are superseded (one slot, newest wins).
  std::map<std::vector<std::string>, std::size_t> newest_grab;
  for (std::size_t i = 0; i < pending.size(); ++i) {
    const ServerRequest& r = pending[i];
    if (r.decoded.ok() && std::holds_alternative<GrabRequest>(r.decoded.message.body)) {
      ++count.grab_requests;
      newest_grab[r.routed.route] = i;
    }
  }
  for (std::size_t i = 0; i < pending.size(); ++i) {
    const ServerRequest& r = pending[i];
    if (!r.decoded.ok()) {
      ++(r.decoded.error == DecodeError::kWrongVersion ? count.wrong_version : count.malformed);
      Log(RefuseUndecodable(socket, r, kName, who));
      continue;
    }
    if (std::holds_alternative<GrabRequest>(r.decoded.message.body) &&
        newest_grab[r.routed.route] != i) {
      ++count.superseded;
      continue;
    }
    Handle(r);
  }
}

CameraServer::CameraServer(Camera& camera, const Endpoint& bind, const CameraServerOptions& options)
    : impl_(std::make_unique<Impl>(camera, bind, options)) {
  impl_->Log(impl_->who + ": serving");
}

CameraServer::~CameraServer() = default;

void CameraServer::Serve(const std::atomic<bool>& stop) {
  ServeUntil({this}, stop, impl_->options.poll_period_s);
}

CameraServerCounters CameraServer::counters() const {
  const auto& c = impl_->count;
  return {c.hellos.load(),        c.grab_requests.load(), c.frames_sent.load(),
          c.grab_failures.load(), c.superseded.load(),    c.malformed.load(),
          c.wrong_version.load(), c.refused.load()};
}

const Endpoint& CameraServer::endpoint() const { return impl_->socket.endpoint(); }
void CameraServer::HandlePending() { impl_->HandleAll(); }
void* CameraServer::poll_handle() { return impl_->socket.socket().handle(); }

}  // namespace fbn::robot::remote
