#include "robot/remote/sim_truth_client.h"

#include <string>
#include <utility>

#include "robot/remote/link_codec.h"
#include "robot/remote/link_socket.h"

namespace fbn::robot::remote {

struct SimTruthClient::Impl {
  Impl(const Endpoint& server, const LinkOptions& o)
      : options((ValidateLinkOptions(o), o)),
        channel(context, server, Role::kRobot, NewSessionId()) {}

  LinkOptions options;
  zmq::context_t context;
  ClientChannel channel;
  int truths = 0;
};

SimTruthClient::SimTruthClient(const Endpoint& server, const LinkOptions& options)
    : impl_(std::make_unique<Impl>(server, options)) {}

SimTruthClient::~SimTruthClient() = default;

SimTruthResult SimTruthClient::Query() {
  Impl& m = *impl_;
  const bool first_contact = m.channel.counters().replies == 0;
  Exchange exchange = m.channel.Request(SimTruthQuery{}, m.options.reply_timeout_s, first_contact);
  if (!exchange.status.ok()) return {std::move(exchange.status), {}};
  auto* reply = std::get_if<SimTruthReply>(&exchange.reply.body);
  if (reply == nullptr) {
    return {{HalError::kProtocol, m.channel.endpoint().ToString() +
                                      ": the robot server answered a ground-truth query with "
                                      "something else"},
            {}};
  }
  ++m.truths;
  return {{}, std::move(reply->truth)};
}

const Endpoint& SimTruthClient::endpoint() const { return impl_->channel.endpoint(); }
int SimTruthClient::truths_received() const { return impl_->truths; }
ChannelCounters SimTruthClient::counters() const { return impl_->channel.counters(); }

}  // namespace fbn::robot::remote
