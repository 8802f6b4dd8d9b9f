// The systemd notify protocol through libsystemd's sd_notify(3): READY=1 once the loop runs,
// WATCHDOG=1 from the loop at half the unit's WatchdogSec (sd_watchdog_enabled(3) reads it from
// WATCHDOG_USEC / WATCHDOG_PID), STOPPING=1 on the way out. Outside systemd (no NOTIFY_SOCKET)
// every call is a no-op. sd_notify opens a datagram socket, sends and closes it: no heap use, so
// it may be called from the operational loop (tests/operational_loop_allocation checks it).
#pragma once

#include "interfaces/service_port.hpp"

namespace strapdown {

class SystemdNotifier final : public ServicePort {
 public:
  SystemdNotifier();
  // True when a supervisor listens (NOTIFY_SOCKET is set).
  bool supervised() const { return supervised_; }
  void ready() override;
  void keep_alive() override;
  TimeNs keep_alive_interval_ns() const override { return keep_alive_interval_ns_; }
  // On the way out, so systemd does not take the exit for a crash while the summary is written.
  void stopping();
  // Counts for the run summary.
  unsigned ready_sent() const { return ready_sent_; }
  unsigned keep_alives_sent() const { return keep_alives_sent_; }
  unsigned send_errors() const { return send_errors_; }

 private:
  void send(const char* state, unsigned& counter);
  bool supervised_ = false;
  TimeNs keep_alive_interval_ns_ = 0;
  unsigned ready_sent_ = 0;
  unsigned keep_alives_sent_ = 0;
  unsigned send_errors_ = 0;
};

}  // namespace strapdown
