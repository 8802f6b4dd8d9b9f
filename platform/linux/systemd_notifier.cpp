#include "platform/linux/systemd_notifier.hpp"

#include <systemd/sd-daemon.h>

#include <cstdint>
#include <cstdlib>

namespace strapdown {

SystemdNotifier::SystemdNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  supervised_ = socket != nullptr && socket[0] != '\0';
  std::uint64_t watchdog_us = 0;
  // > 0 only when WATCHDOG_USEC is set and WATCHDOG_PID (if set) is this process.
  if (sd_watchdog_enabled(0, &watchdog_us) > 0 && watchdog_us > 0) {
    // Half the timeout, as sd_watchdog_enabled(3) recommends: one late keep-alive is not a restart.
    keep_alive_interval_ns_ = static_cast<TimeNs>(watchdog_us) * kNsPerUs / 2;
  }
}

void SystemdNotifier::send(const char* state, unsigned& counter) {
  if (!supervised_) return;
  if (sd_notify(0, state) > 0) {
    ++counter;
  } else {
    ++send_errors_;
  }
}

void SystemdNotifier::ready() { send("READY=1", ready_sent_); }
void SystemdNotifier::keep_alive() { send("WATCHDOG=1", keep_alives_sent_); }
void SystemdNotifier::stopping() {
  unsigned ignored = 0;
  send("STOPPING=1", ignored);
}

}  // namespace strapdown
