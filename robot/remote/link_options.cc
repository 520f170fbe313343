#include "robot/remote/link_options.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "robot/remote/link_socket.h"

namespace fbn::robot::remote {

void ValidateLinkOptions(const LinkOptions& options) {
  std::vector<std::string> problems;
  const auto positive = [&](const char* name, double value) {
    if (!(std::isfinite(value) && value > 0.0)) {
      problems.push_back(std::string(name) + " = " + SecondsText(value) +
                         " (must be positive and finite)");
    }
  };
  positive("connect_timeout_s", options.connect_timeout_s);
  positive("reply_timeout_s", options.reply_timeout_s);
  if (!(options.heartbeat_period_s > 0.0 && options.heartbeat_period_s <= kMaxHeartbeatPeriod_s)) {
    problems.push_back("heartbeat_period_s = " + SecondsText(options.heartbeat_period_s) +
                       " (must be in (0, " + SecondsText(kMaxHeartbeatPeriod_s) + "])");
  }
  if (problems.empty()) return;
  std::string text = "link options:";
  for (const std::string& p : problems) text += " " + p + ";";
  text.pop_back();
  throw std::invalid_argument(text);
}

}  // namespace fbn::robot::remote
