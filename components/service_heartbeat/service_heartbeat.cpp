#include "components/service_heartbeat/service_heartbeat.hpp"

namespace strapdown {

void ServiceHeartbeat::run(const FrameContext& frame) {
  if (!started_) {
    started_ = true;
    service_.ready();
    ++counters_.ready_sent;
    // The first keep-alive goes with READY, so the watchdog's first period starts from here.
    last_keep_alive_ns_ = frame.frame_time_ns;
    if (service_.keep_alive_interval_ns() > 0) {
      service_.keep_alive();
      ++counters_.keep_alives_sent;
    }
    return;
  }
  const TimeNs interval_ns = service_.keep_alive_interval_ns();
  if (interval_ns <= 0) return;
  // A backward clock step must not silence the keep-alives: re-anchor on it.
  if (frame.frame_time_ns - last_keep_alive_ns_ >= interval_ns || frame.frame_time_ns < last_keep_alive_ns_) {
    last_keep_alive_ns_ = frame.frame_time_ns;
    service_.keep_alive();
    ++counters_.keep_alives_sent;
  }
}

}  // namespace strapdown
