// A schedule clock that moves only when asked: sleeping jumps to the wake-up time. Simulation
// and replay run as fast as the CPU allows and give the same output every time.
#pragma once

#include "interfaces/clock_port.hpp"

namespace strapdown {

class SimClock final : public ClockPort {
 public:
  explicit SimClock(TimeNs start_ns = 0) : now_ns_(start_ns) {}
  TimeNs now_ns() override { return now_ns_; }
  void sleep_until_ns(TimeNs t_ns) override {
    if (t_ns > now_ns_) now_ns_ = t_ns;
  }
  void set_ns(TimeNs t_ns) { now_ns_ = t_ns; }  // tests: jumps, either way
  void advance_ns(TimeNs dt_ns) { now_ns_ += dt_ns; }

 private:
  TimeNs now_ns_;
};

}  // namespace strapdown
