#include "robot/remote/link_socket.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iterator>
#include <random>
#include <stdexcept>

#include <zmq_addon.hpp>

namespace fbn::robot::remote {
namespace {

/// Frames a client accepts (ZMQ_MAXMSGSIZE): the largest message decoding accepts.
constexpr std::int64_t kMaxReplyBytes = static_cast<std::int64_t>(kMaxMessageBytes);
/// Messages a one-way channel queues while its connection is busy.
constexpr int kOneWayQueue = 4;

int ResolvedPort(zmq::socket_t& socket) {
  const std::string bound = socket.get(zmq::sockopt::last_endpoint);
  const std::size_t colon = bound.rfind(':');
  return colon == std::string::npos ? 0 : std::atoi(bound.c_str() + colon + 1);
}

double ToSeconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

std::chrono::steady_clock::duration Seconds(double seconds) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(seconds));
}

std::string SecondsText(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", seconds);
  return text;
}

ServerSocket::ServerSocket(zmq::context_t& context, zmq::socket_type type, const Endpoint& bind,
                           std::size_t max_message_bytes)
    : socket_(context, type), endpoint_(bind) {
  socket_.set(zmq::sockopt::linger, 0);
  socket_.set(zmq::sockopt::maxmsgsize, static_cast<std::int64_t>(max_message_bytes));
  try {
    socket_.bind(bind.ZmqAddress());
  } catch (const zmq::error_t& e) {
    throw std::runtime_error(bind.ToString() + ": cannot bind: " + e.what());
  }
  endpoint_.port = ResolvedPort(socket_);
}

std::optional<RoutedMessage> ServerSocket::TryReceive() {
  std::vector<zmq::message_t> parts;
  try {
    if (!zmq::recv_multipart(socket_, std::back_inserter(parts), zmq::recv_flags::dontwait)) {
      return std::nullopt;
    }
  } catch (const zmq::error_t&) {
    return std::nullopt;  // EINTR: the caller polls again
  }
  if (parts.empty()) return std::nullopt;
  RoutedMessage message;
  message.payload = parts.back().to_string();
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) message.route.push_back(parts[i].to_string());
  return message;
}

bool ServerSocket::Send(const std::vector<std::string>& route, const std::string& payload) {
  std::vector<zmq::const_buffer> parts;
  for (const std::string& frame : route) parts.push_back(zmq::buffer(frame));
  parts.push_back(zmq::buffer(payload));
  try {
    return zmq::send_multipart(socket_, parts, zmq::send_flags::dontwait).has_value();
  } catch (const zmq::error_t&) {
    return false;
  }
}

bool ServerSocket::Publish(const std::string& payload) {
  try {
    return socket_.send(zmq::buffer(payload), zmq::send_flags::dontwait).has_value();
  } catch (const zmq::error_t&) {
    return false;
  }
}

void Reply(ServerSocket& socket, const ServerRequest& request, const LinkBody& body) {
  const LinkMessage& asked = request.decoded.message;
  socket.Send(request.routed.route, EncodeMessage({asked.request_id, asked.session_id, body}));
}

std::string RefuseUndecodable(ServerSocket& socket, const ServerRequest& request,
                              const std::string& name, const std::string& who) {
  const DecodeResult& decoded = request.decoded;
  std::string line;
  std::string answer;
  if (decoded.error == DecodeError::kWrongVersion) {
    const std::string theirs = std::to_string(decoded.peer_version);
    const std::string ours = std::to_string(kProtocolVersion);
    line = who + ": refused a request of protocol version " + theirs + " (this build speaks " +
           ours + ")";
    answer = name + " speaks protocol version " + ours + ", the request was version " + theirs;
  } else {
    line = who + ": malformed request (" + decoded.problem + ")";
    answer = name + ": malformed request: " + decoded.problem;
  }
  Reply(socket, request, ErrorReply{{HalError::kProtocol, answer}});
  return line;
}

bool PollIn(const std::vector<void*>& sockets, double timeout_s) {
  std::vector<zmq::pollitem_t> items;
  for (void* socket : sockets) items.push_back({socket, 0, ZMQ_POLLIN, 0});
  const auto timeout =
      std::chrono::milliseconds(static_cast<long>(std::ceil(std::max(0.0, timeout_s) * 1000.0)));
  try {
    return zmq::poll(items, timeout) > 0;
  } catch (const zmq::error_t&) {
    return false;  // EINTR
  }
}

ClientChannel::ClientChannel(zmq::context_t& context, const Endpoint& server, Role role,
                             std::uint64_t session_id, bool one_way)
    : context_(context),
      endpoint_(server),
      server_name_(std::string(ToString(role)) + " server"),
      session_id_(session_id),
      one_way_(one_way) {
  Open();
}

ClientChannel::~ClientChannel() = default;

void ClientChannel::Open() {
  socket_.emplace(context_, zmq::socket_type::dealer);
  socket_->set(zmq::sockopt::linger, 0);
  socket_->set(zmq::sockopt::maxmsgsize, kMaxReplyBytes);
  if (one_way_) {
    // Heartbeats go only to a live connection and never pile up for a server that is gone.
    socket_->set(zmq::sockopt::immediate, true);
    socket_->set(zmq::sockopt::sndhwm, kOneWayQueue);
  }
  try {
    socket_->connect(endpoint_.ZmqAddress());
  } catch (const zmq::error_t&) {
    // An address ZeroMQ rejects (a bind-only "*"): requests time out, naming the endpoint.
  }
}

void ClientChannel::Reset() {
  ++counters_.socket_resets;
  socket_.reset();
  Open();
}

HalStatus ClientChannel::Failure(HalError error, const std::string& what) const {
  return {error, endpoint_.ToString() + ": " + what};
}

ChannelCounters ClientChannel::counters() const { return counters_; }

bool ClientChannel::SendOneWay(const LinkBody& body) {
  const std::string payload = EncodeMessage({0, session_id_, body});
  try {
    return socket_->send(zmq::buffer(payload), zmq::send_flags::dontwait).has_value();
  } catch (const zmq::error_t&) {
    return false;
  }
}

std::optional<Exchange> ClientChannel::Judge(const std::string& payload, std::uint64_t request_id) {
  DecodeResult decoded = DecodeMessage(payload);
  if (decoded.error == DecodeError::kWrongVersion) {
    return Exchange{
        Failure(HalError::kProtocol, "the " + server_name_ + " speaks protocol version " +
                                         std::to_string(decoded.peer_version) +
                                         ", this build speaks " + std::to_string(kProtocolVersion)),
        {}};
  }
  const std::uint64_t id = decoded.message.request_id;
  if (id != request_id && (decoded.ok() || id != 0)) {
    ++counters_.late_replies_dropped;
    return std::nullopt;
  }
  if (!decoded.ok()) {
    return Exchange{Failure(HalError::kProtocol,
                            "the " + server_name_ + " sent a malformed reply: " + decoded.problem),
                    {}};
  }
  ++counters_.replies;
  if (const auto* error = std::get_if<ErrorReply>(&decoded.message.body)) {
    return Exchange{Failure(error->status.error, error->status.message), {}};
  }
  Exchange exchange;
  exchange.reply = std::move(decoded.message);
  return exchange;
}

Exchange ClientChannel::Request(const LinkBody& body, double timeout_s, bool first_contact) {
  ++counters_.requests;
  const std::uint64_t id = next_request_id_++;
  const std::string payload = EncodeMessage({id, session_id_, body});
  bool queued = false;
  try {
    queued = socket_->send(zmq::buffer(payload), zmq::send_flags::dontwait).has_value();
  } catch (const zmq::error_t&) {
  }
  if (!queued) {
    Reset();
    return {Failure(HalError::kDisconnected, "cannot queue a request for the " + server_name_), {}};
  }
  const auto deadline = std::chrono::steady_clock::now() + Seconds(timeout_s);
  for (;;) {
    const double remaining_s = ToSeconds(deadline - std::chrono::steady_clock::now());
    if (remaining_s <= 0.0) break;
    if (!PollIn({socket_->handle()}, remaining_s)) continue;
    std::vector<zmq::message_t> parts;
    try {
      if (!zmq::recv_multipart(*socket_, std::back_inserter(parts), zmq::recv_flags::dontwait)) {
        continue;
      }
    } catch (const zmq::error_t&) {
      continue;
    }
    if (parts.empty()) continue;
    if (std::optional<Exchange> exchange = Judge(parts.back().to_string(), id)) {
      if (exchange->status.error == HalError::kProtocol) Reset();
      return std::move(*exchange);
    }
  }
  ++counters_.timeouts;
  Reset();
  const std::string what =
      first_contact ? "no " + server_name_ + " answered within " + SecondsText(timeout_s)
                    : "the " + server_name_ + " did not answer within " + SecondsText(timeout_s);
  return {Failure(HalError::kDisconnected, what), {}};
}

std::uint64_t NewSessionId() {
  std::random_device device;
  std::uint64_t id = 0;
  while (id == 0) {
    id = (std::uint64_t{device()} << 32) ^ device() ^
         static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  }
  return id;
}

}  // namespace fbn::robot::remote
