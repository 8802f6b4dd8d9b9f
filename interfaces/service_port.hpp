// Service-manager port: how the node tells its supervisor that it is up and still running.
// Linux implements it with systemd's notify protocol (platform/linux/systemd_notifier); with no
// supervisor it does nothing. keep_alive() is called from inside the cyclic loop (by the
// service_heartbeat component), so a loop that stalls stops the keep-alives and the supervisor's
// watchdog restarts the node: the keep-alive proves the loop runs, not merely that the process lives.
#pragma once

#include "interfaces/clock_port.hpp"

namespace strapdown {

class ServicePort {
 public:
  virtual ~ServicePort() = default;
  // Once, from the first minor frame: start-up is complete and the loop runs.
  virtual void ready() = 0;
  // From the loop, at least every keep_alive_interval_ns().
  virtual void keep_alive() = 0;
  // How often keep_alive() must come; 0 when the supervisor runs no watchdog (ready() only).
  virtual TimeNs keep_alive_interval_ns() const = 0;
};

}  // namespace strapdown
