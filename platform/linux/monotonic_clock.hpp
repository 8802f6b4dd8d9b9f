// The node's clock: CLOCK_MONOTONIC, sleeping on absolute times (clock_nanosleep TIMER_ABSTIME)
// so the frame schedule does not drift by the time spent computing.
#pragma once

#include <cerrno>
#include <ctime>

#include "interfaces/clock_port.hpp"

namespace strapdown {

class MonotonicClock final : public ClockPort {
 public:
  static constexpr TimeNs kSpinBelowNs = 500 * kNsPerUs;
  TimeNs now_ns() override {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<TimeNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
  }
  void sleep_until_ns(TimeNs t_ns) override {
    // Strap settle waits are tens of microseconds: a sleep would hand the CPU away for a whole
    // scheduler tick under load, so short waits spin, as a microcontroller's delay_us would.
    if (t_ns - now_ns() < kSpinBelowNs) {
      while (now_ns() < t_ns) {
      }
      return;
    }
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(t_ns / kNsPerSecond);
    ts.tv_nsec = static_cast<long>(t_ns % kNsPerSecond);
    // A signal (SIGINT) interrupts the sleep; the loop then checks its stop flag.
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  }
};

}  // namespace strapdown
