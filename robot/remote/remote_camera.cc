#include "robot/remote/remote_camera.h"

#include <string>

#include "robot/remote/link_codec.h"
#include "robot/remote/link_socket.h"

namespace fbn::robot::remote {
namespace {

bool SameModel(const nav::PinholeCamera& a, const nav::PinholeCamera& b) {
  return a.width_px() == b.width_px() && a.height_px() == b.height_px() &&
         a.alpha_x_px() == b.alpha_x_px() && a.alpha_y_px() == b.alpha_y_px() &&
         a.c_x_px() == b.c_x_px() && a.c_y_px() == b.c_y_px();
}

std::string ModelText(const nav::PinholeCamera& m) {
  return std::to_string(m.width_px()) + " × " + std::to_string(m.height_px()) + " px, α = (" +
         std::to_string(m.alpha_x_px()) + ", " + std::to_string(m.alpha_y_px()) + "), c = (" +
         std::to_string(m.c_x_px()) + ", " + std::to_string(m.c_y_px()) + ")";
}

}  // namespace

struct RemoteCamera::Impl {
  Impl(const Endpoint& server, const LinkOptions& o)
      : options((ValidateLinkOptions(o), o)),
        channel(context, server, Role::kCamera, NewSessionId()) {}

  HalStatus Fail(HalError error, const std::string& what) const {
    return {error, channel.endpoint().ToString() + ": " + what};
  }
  HalStatus Greet(double timeout_s, bool first_contact);
  HalStatus Accept(const Frame& frame) const;

  LinkOptions options;
  zmq::context_t context;
  ClientChannel channel;
  nav::PinholeCamera model = nav::PinholeCamera::Wat902a();
  HalClock clock = HalClock::kSystem;
  bool greeted = false;  ///< the model and clock are the server's
  bool linked = false;   ///< the last exchange worked: no hello needed
  HalStatus status;
  int frames = 0;
};

HalStatus RemoteCamera::Impl::Greet(double timeout_s, bool first_contact) {
  Exchange exchange = channel.Request(Hello{Role::kCamera}, timeout_s, first_contact);
  if (!exchange.status.ok()) return exchange.status;
  const auto* reply = std::get_if<HelloReply>(&exchange.reply.body);
  if (reply == nullptr || reply->role != Role::kCamera || !reply->camera) {
    return Fail(HalError::kProtocol, "the camera server answered hello with something else");
  }
  if (greeted && (!SameModel(*reply->camera, model) || reply->clock != clock)) {
    return Fail(HalError::kProtocol, "the camera server's model or clock changed (was " +
                                         ModelText(model) + ", " + ToString(clock) + "; now " +
                                         ModelText(*reply->camera) + ", " + ToString(reply->clock) +
                                         ")");
  }
  model = *reply->camera;
  clock = reply->clock;
  greeted = true;
  linked = true;
  return {};
}

HalStatus RemoteCamera::Impl::Accept(const Frame& frame) const {
  if (!frame.status.ok()) return Fail(frame.status.error, frame.status.message);
  if (!frame.model || !SameModel(*frame.model, model)) {
    return Fail(
        HalError::kProtocol,
        "a frame not of the camera model the server said hello with (" + ModelText(model) + ")");
  }
  return {};
}

RemoteCamera::RemoteCamera(const Endpoint& server, const LinkOptions& options)
    : impl_(std::make_unique<Impl>(server, options)) {
  impl_->status = impl_->Greet(options.connect_timeout_s, true);
}

RemoteCamera::~RemoteCamera() = default;

GrabResult RemoteCamera::Grab() {
  Impl& m = *impl_;
  if (!m.linked) {
    m.status = m.Greet(m.options.reply_timeout_s, false);
    if (!m.status.ok()) return {m.status, {}};
  }
  Exchange exchange = m.channel.Request(GrabRequest{}, m.options.reply_timeout_s);
  if (!exchange.status.ok()) {
    m.linked = false;
    m.status = exchange.status;
    return {m.status, {}};
  }
  auto* frame = std::get_if<Frame>(&exchange.reply.body);
  if (frame == nullptr) {
    m.linked = false;
    m.status = m.Fail(HalError::kProtocol, "the camera server answered a grab with no frame");
    return {m.status, {}};
  }
  m.status = m.Accept(*frame);
  if (!m.status.ok()) {
    m.linked = !frame->status.ok();  // the served camera's trouble: the link itself is fine
    return {m.status, {}};
  }
  ++m.frames;
  return {{}, std::move(frame->frame)};
}

const nav::PinholeCamera& RemoteCamera::model() const { return impl_->model; }
HalClock RemoteCamera::clock() const { return impl_->clock; }
const HalStatus& RemoteCamera::status() const { return impl_->status; }
const Endpoint& RemoteCamera::endpoint() const { return impl_->channel.endpoint(); }
int RemoteCamera::frames_received() const { return impl_->frames; }
ChannelCounters RemoteCamera::counters() const { return impl_->channel.counters(); }

}  // namespace fbn::robot::remote
