#pragma once
/// @file
/// The ZeroMQ plumbing under the links (internal to robot/remote/): a server's bound socket and
/// a client's request channel with timeouts. Every call here returns within its timeout and
/// never throws for trouble on the wire; only binding a server socket throws (configuration).
///
/// The client channel is a DEALER socket talking to the server's ROUTER. Each request carries a
/// fresh request id; replies with another id (late ones, to requests that timed out) are
/// dropped. A request that times out closes the socket and opens a new one (the Lazy Pirate
/// pattern), so nothing queued for a dead server is delivered when a new one starts there.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <zmq.hpp>

#include "robot/hal/hal.h"
#include "robot/remote/endpoint.h"
#include "robot/remote/link_codec.h"
#include "robot/remote/link_options.h"

namespace fbn::robot::remote {

/// The largest request a server accepts (ZMQ_MAXMSGSIZE; a larger one drops the peer):
/// requests are small, only frames are large.
inline constexpr std::size_t kMaxRequestBytes = 64 * 1024;

/// Requests a server takes in one HandlePending, so a flood from one peer cannot starve its
/// periodic checks (the heartbeat) or its stop flag.
inline constexpr int kMaxRequestsPerRound = 256;

/// Seconds as a steady-clock duration.
std::chrono::steady_clock::duration Seconds(double seconds);
/// "3 s", "0.25 s".
std::string SecondsText(double seconds);

/// A message received on a ROUTER: the routing frames to answer along, and the payload.
struct RoutedMessage {
  std::vector<std::string> route;
  std::string payload;
};

/// A server's bound socket (ROUTER for requests, PUB for the status stream).
class ServerSocket {
 public:
  /// Binds at once. Throws std::runtime_error naming the endpoint when it cannot ("tcp://…: cannot
  /// bind: Address already in use").
  ServerSocket(zmq::context_t& context, zmq::socket_type type, const Endpoint& bind,
               std::size_t max_message_bytes);
  /// Where it is bound, port 0 resolved to the port taken.
  const Endpoint& endpoint() const { return endpoint_; }
  zmq::socket_t& socket() { return socket_; }

  /// The next message waiting, without blocking; nullopt when none (or on an interrupted call).
  std::optional<RoutedMessage> TryReceive();
  /// Sends without blocking; a reply to a peer that is gone or not keeping up is dropped (false).
  bool Send(const std::vector<std::string>& route, const std::string& payload);
  /// Publishes one message (PUB) without blocking; false when ZeroMQ dropped it.
  bool Publish(const std::string& payload);

 private:
  zmq::socket_t socket_;
  Endpoint endpoint_;
};

/// A request a server received, decoded and checked.
struct ServerRequest {
  RoutedMessage routed;  ///< where it came from
  DecodeResult decoded;  ///< ok, or what is wrong with it
  /// When it was taken off the socket: a client's sign of life dates from here, however long
  /// the server took to get to it.
  std::chrono::steady_clock::time_point arrived = std::chrono::steady_clock::now();
};

/// Answers `request` with `body`, carrying its request and session ids; dropped if the peer is
/// gone.
void Reply(ServerSocket& socket, const ServerRequest& request, const LinkBody& body);

/// Answers a request that did not decode with an ErrorReply (kProtocol, "<name> speaks protocol
/// version 1, the request was version 2" or "<name>: malformed request: …") and returns the log
/// line for it: "<who>: refused a request of protocol version 2 (this build speaks 1)" or
/// "<who>: malformed request (frame.image: …)". `name` is the server's kind ("robot server"),
/// `who` also its endpoint.
std::string RefuseUndecodable(ServerSocket& socket, const ServerRequest& request,
                              const std::string& name, const std::string& who);

/// Waits up to timeout_s for any of `sockets` (ZeroMQ socket handles) to have a message. False on
/// a timeout or an interrupted wait (a signal).
bool PollIn(const std::vector<void*>& sockets, double timeout_s);

struct Exchange {
  HalStatus status;   ///< ok, or why there is no reply (naming the endpoint)
  LinkMessage reply;  ///< when ok
};

/// A client's DEALER channel to one server. One caller at a time.
class ClientChannel {
 public:
  /// Connects (ZeroMQ connects in the background: nothing here waits or fails). A one_way
  /// channel (heartbeats) queues messages only on a live connection, a few at most.
  ClientChannel(zmq::context_t& context, const Endpoint& server, Role role,
                std::uint64_t session_id, bool one_way = false);
  ~ClientChannel();

  /// Sends `body` and waits up to timeout_s for its reply. first_contact words a timeout as
  /// "no robot server answered within 3 s" rather than "the robot server did not answer within
  /// 1 s". An ErrorReply comes back as its status; another version, a malformed reply or a
  /// timeout as kProtocol or kDisconnected, each naming the endpoint.
  Exchange Request(const LinkBody& body, double timeout_s, bool first_contact = false);
  /// Sends a one-way message (a heartbeat) without blocking; false when it could not be queued.
  bool SendOneWay(const LinkBody& body);

  const Endpoint& endpoint() const { return endpoint_; }
  /// "robot server", "camera server".
  const std::string& server_name() const { return server_name_; }
  ChannelCounters counters() const;

 private:
  void Open();
  void Reset();
  HalStatus Failure(HalError error, const std::string& what) const;
  /// The reply to request_id from one received payload: nullopt to keep waiting (a late reply).
  std::optional<Exchange> Judge(const std::string& payload, std::uint64_t request_id);

  zmq::context_t& context_;
  Endpoint endpoint_;
  std::string server_name_;
  std::uint64_t session_id_;
  bool one_way_;
  std::uint64_t next_request_id_ = 1;
  std::optional<zmq::socket_t> socket_;
  ChannelCounters counters_;
};

/// A random 64-bit session id, never 0.
std::uint64_t NewSessionId();

}  // namespace fbn::robot::remote
