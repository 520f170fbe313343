#include "robot/remote/link_server.h"

#include "robot/remote/link_socket.h"

namespace fbn::robot::remote {

void ServeUntil(const std::vector<LinkServer*>& servers, const std::atomic<bool>& stop,
                double poll_period_s) {
  std::vector<void*> handles;
  for (LinkServer* server : servers) handles.push_back(server->poll_handle());
  while (!stop.load()) {
    PollIn(handles, poll_period_s);
    for (LinkServer* server : servers) server->HandlePending();
  }
}

}  // namespace fbn::robot::remote
