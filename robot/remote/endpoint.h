#pragma once
/// @file
/// Where a link server listens and a client connects: "tcp://HOST:PORT" (docs/remote.md). Only
/// TCP; HOST is a host name or an IPv4 address, or "*" for a server binding every interface.

#include <optional>
#include <string>
#include <string_view>

namespace fbn::robot::remote {

struct Endpoint {
  std::string host;  ///< a host name, an IPv4 address, or "*" (bind only: every interface)
  int port = 0;      ///< 1–65535; 0 only for a bind: any free port (the server says which)
  /// "tcp://HOST:PORT", the form ParseEndpoint reads and every link message names.
  std::string ToString() const;
  /// The ZeroMQ address: as ToString, with port 0 written "*" (ZeroMQ's free port).
  std::string ZmqAddress() const;
  bool operator==(const Endpoint&) const = default;
};

struct EndpointParse {
  std::optional<Endpoint> endpoint;  ///< set when the text parsed
  /// Otherwise what is wrong, naming the text: "remote:tcp://x: expected tcp://HOST:PORT with
  /// PORT 1–65535".
  std::string problem;
};

/// Parses "tcp://HOST:PORT" to connect to (HOST not "*", PORT 1–65535), optionally prefixed
/// "remote:" (a HAL source as the CLI spells it; the problem then names the whole source).
/// Never throws.
EndpointParse ParseEndpoint(std::string_view text);
/// Parses "tcp://HOST:PORT" to bind: HOST may be "*" (every interface), PORT 0 (any free port).
EndpointParse ParseBindEndpoint(std::string_view text);

/// A loopback endpoint on a free port (port 0), for servers in tests and benchmarks.
Endpoint LoopbackAnyPort();

}  // namespace fbn::robot::remote
