#include "robot/remote/endpoint.h"

#include <cctype>

namespace fbn::robot::remote {
namespace {

constexpr std::string_view kRemotePrefix = "remote:";
constexpr std::string_view kTcpPrefix = "tcp://";
constexpr int kMaxPort = 65535;
constexpr std::size_t kMaxHostBytes = 253;  // the DNS limit

bool ValidHost(std::string_view host) {
  if (host == "*") return true;
  if (host.empty() || host.size() > kMaxHostBytes) return false;
  for (const char c : host) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-') return false;
  }
  return true;
}

/// 0–65535 written in decimal digits only, else -1.
int ParsePort(std::string_view text) {
  if (text.empty() || text.size() > 5) return -1;
  int port = 0;
  for (const char c : text) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return -1;
    port = 10 * port + (c - '0');
  }
  return port <= kMaxPort ? port : -1;
}

EndpointParse Parse(std::string_view text, bool bind) {
  EndpointParse result;
  result.problem = std::string(text) + ": expected tcp://HOST:PORT with PORT " +
                   (bind ? "0–65535 (0: any free port)" : "1–65535");
  std::string_view rest = text;
  if (rest.starts_with(kRemotePrefix)) rest.remove_prefix(kRemotePrefix.size());
  if (!rest.starts_with(kTcpPrefix)) return result;
  rest.remove_prefix(kTcpPrefix.size());
  const std::size_t colon = rest.rfind(':');
  if (colon == std::string_view::npos) return result;
  const std::string_view host = rest.substr(0, colon);
  const int port = ParsePort(rest.substr(colon + 1));
  if (!ValidHost(host) || port < (bind ? 0 : 1) || (!bind && host == "*")) return result;
  result.endpoint = Endpoint{std::string(host), port};
  result.problem.clear();
  return result;
}

}  // namespace

std::string Endpoint::ToString() const {
  return std::string(kTcpPrefix) + host + ":" + std::to_string(port);
}

std::string Endpoint::ZmqAddress() const {
  return std::string(kTcpPrefix) + host + ":" + (port == 0 ? "*" : std::to_string(port));
}

EndpointParse ParseEndpoint(std::string_view text) { return Parse(text, false); }

EndpointParse ParseBindEndpoint(std::string_view text) { return Parse(text, true); }

Endpoint LoopbackAnyPort() { return {"127.0.0.1", 0}; }

}  // namespace fbn::robot::remote
