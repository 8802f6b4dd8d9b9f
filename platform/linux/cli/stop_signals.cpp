#include "platform/linux/cli/stop_signals.hpp"

#include <csignal>
#include <cstring>

namespace strapdown::cli {
namespace {

volatile std::sig_atomic_t g_received = 0;

void on_stop(int signal) {
  if (g_received == 0) g_received = signal;
}

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};

}  // namespace

StopSignals::StopSignals() {
  struct sigaction action {};
  action.sa_handler = on_stop;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a read from a pipe or a terminal returns EINTR
  for (int s : kSignals) sigaction(s, &action, nullptr);
}

int StopSignals::received() { return g_received; }

const char* StopSignals::name(int signal) {
  switch (signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGHUP: return "SIGHUP";
    default: return "a signal";
  }
}

void StopSignals::terminate_if_signalled() {
  const int s = g_received;
  if (s == 0) return;
  std::signal(s, SIG_DFL);
  std::raise(s);
}

}  // namespace strapdown::cli
