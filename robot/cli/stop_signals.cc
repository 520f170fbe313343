#include "robot/cli/stop_signals.h"

#include <csignal>

namespace fbn::robot {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
std::atomic<Robot*> g_interrupt{nullptr};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free &&
              std::atomic<Robot*>::is_always_lock_free);

extern "C" void StopOnSignal(int signal) {
  g_signal.store(signal);
  g_stop.store(true);
  if (Robot* robot = g_interrupt.load()) robot->Interrupt();  // sets an atomic flag only
}

}  // namespace

StopSignals::StopSignals(Robot* interrupt) {
  g_interrupt.store(interrupt);
  struct sigaction action {};
  action.sa_handler = StopOnSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a blocking call returns at once with EINTR
  for (std::size_t i = 0; i < kSignals.size(); ++i) {
    ::sigaction(kSignals[i], &action, &previous_[i]);
  }
}

StopSignals::~StopSignals() {
  for (std::size_t i = 0; i < kSignals.size(); ++i) {
    ::sigaction(kSignals[i], &previous_[i], nullptr);
  }
  g_interrupt.store(nullptr);
}

const std::atomic<bool>& StopSignals::flag() { return g_stop; }
int StopSignals::signal_number() { return g_signal.load(); }

}  // namespace fbn::robot
