// The systemd notify protocol (sd_notify(3), written here rather than linked from libsystemd):
// READY=1 once the loop runs, WATCHDOG=1 from the loop at half the unit's WatchdogSec (read from
// WATCHDOG_USEC / WATCHDOG_PID, as sd_watchdog_enabled(3) does), STOPPING=1 on the way out. Each
// is one datagram to the AF_UNIX socket named by NOTIFY_SOCKET (a path, or '@' for the abstract
// namespace). Outside systemd (no NOTIFY_SOCKET) every call is a no-op. Linking libsystemd for
// these two calls mapped it and the five libraries it needs (gcrypt, gpg-error, zstd, lz4, lzma)
// into every node: ~0.9 MB of the resident set (issue 13: <= 8 MB). The address is parsed and
// the socket opened once, at construction; a send is one sendto() with no heap use, so it may be
// called from the operational loop (tests/operational_loop_allocation checks it).
#pragma once

#include <sys/socket.h>
#include <sys/un.h>

#include "interfaces/service_port.hpp"

namespace strapdown {

class SystemdNotifier final : public ServicePort {
 public:
  SystemdNotifier();
  ~SystemdNotifier();
  SystemdNotifier(const SystemdNotifier&) = delete;
  SystemdNotifier& operator=(const SystemdNotifier&) = delete;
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
  int fd_ = -1;
  sockaddr_un address_{};
  socklen_t address_size_ = 0;  // 0: NOTIFY_SOCKET unusable (too long, not a unix socket)
  TimeNs keep_alive_interval_ns_ = 0;
  unsigned ready_sent_ = 0;
  unsigned keep_alives_sent_ = 0;
  unsigned send_errors_ = 0;
};

}  // namespace strapdown
