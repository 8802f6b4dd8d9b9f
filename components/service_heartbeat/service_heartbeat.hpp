// service_heartbeat: tells the service manager, from inside the cyclic loop, that the loop runs.
// READY once in the first frame; a keep-alive whenever the port's interval has passed on the
// frame clock. Because it is a task of the loop, a stalled loop sends nothing and the
// supervisor's watchdog fires; a keep-alive is never sent from another thread on the loop's behalf.
#pragma once

#include <cstdint>

#include "interfaces/runnable.hpp"
#include "interfaces/service_port.hpp"

namespace strapdown {

class ServiceHeartbeat final : public Runnable {
 public:
  struct Counters {
    std::uint32_t ready_sent = 0;
    std::uint32_t keep_alives_sent = 0;
  };

  explicit ServiceHeartbeat(ServicePort& service) : service_(service) {}
  void run(const FrameContext& frame) override;
  const Counters& counters() const { return counters_; }

 private:
  ServicePort& service_;
  Counters counters_;
  bool started_ = false;
  TimeNs last_keep_alive_ns_ = 0;
};

}  // namespace strapdown
