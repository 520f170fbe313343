#include "robot/remote/status_link.h"

#include <atomic>
#include <string>

#include "robot/remote/link_socket.h"

namespace fbn::robot::remote {

struct StatusPublisher::Impl {
  explicit Impl(const Endpoint& bind)
      : socket(context, zmq::socket_type::pub, bind, kMaxRequestBytes) {}
  zmq::context_t context;
  ServerSocket socket;
  std::atomic<int> published{0};
};

StatusPublisher::StatusPublisher(const Endpoint& bind) : impl_(std::make_unique<Impl>(bind)) {}
StatusPublisher::~StatusPublisher() = default;

void StatusPublisher::Publish(const CycleStatus& status) {
  if (impl_->socket.Publish(EncodeMessage({0, 0, status}))) ++impl_->published;
}

const Endpoint& StatusPublisher::endpoint() const { return impl_->socket.endpoint(); }
int StatusPublisher::published() const { return impl_->published.load(); }

struct StatusSubscriber::Impl {
  explicit Impl(const Endpoint& publisher)
      : endpoint(publisher), socket(context, zmq::socket_type::sub) {
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::conflate, true);  // newest wins; must precede connect
    socket.set(zmq::sockopt::maxmsgsize, static_cast<std::int64_t>(kMaxMessageBytes));
    socket.set(zmq::sockopt::subscribe, "");
    try {
      socket.connect(endpoint.ZmqAddress());
    } catch (const zmq::error_t&) {
      // An address ZeroMQ rejects: Receive times out, naming the endpoint.
    }
  }
  HalStatus Fail(HalError error, const std::string& what) const {
    return {error, endpoint.ToString() + ": " + what};
  }
  Endpoint endpoint;
  zmq::context_t context;
  zmq::socket_t socket;
};

StatusSubscriber::StatusSubscriber(const Endpoint& publisher)
    : impl_(std::make_unique<Impl>(publisher)) {}
StatusSubscriber::~StatusSubscriber() = default;

StatusReceipt StatusSubscriber::Receive(double timeout_s) {
  zmq::message_t message;
  bool received = false;
  if (PollIn({impl_->socket.handle()}, timeout_s)) {
    try {
      received = impl_->socket.recv(message, zmq::recv_flags::dontwait).has_value();
    } catch (const zmq::error_t&) {
    }
  }
  if (!received) {
    return {impl_->Fail(HalError::kTimeout, "no cycle status within " + SecondsText(timeout_s)),
            std::nullopt};
  }
  DecodeResult decoded = DecodeMessage(message.to_string_view());
  if (!decoded.ok()) return {impl_->Fail(HalError::kProtocol, decoded.problem), std::nullopt};
  auto* cycle = std::get_if<CycleStatus>(&decoded.message.body);
  if (cycle == nullptr) {
    return {impl_->Fail(HalError::kProtocol, "a message that is not a cycle status"), std::nullopt};
  }
  return {{}, std::move(*cycle)};
}

const Endpoint& StatusSubscriber::endpoint() const { return impl_->endpoint; }

}  // namespace fbn::robot::remote
