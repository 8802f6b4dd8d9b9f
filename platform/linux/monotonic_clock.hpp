// The node's clock: CLOCK_MONOTONIC, sleeping on absolute times (clock_nanosleep TIMER_ABSTIME)
// so the frame schedule does not drift by the time spent computing.
#pragma once

#include <cerrno>
#include <ctime>

#include "interfaces/clock_port.hpp"

namespace strapdown {

class MonotonicClock final : public ClockPort {
 public:
  TimeNs now_ns() override {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<TimeNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
  }
  // Every wait sleeps, the strap's tens of microseconds too: a spun wait is a core's time burnt
  // for nothing, and the sequencer asks for its settle times as wake-ups of the executive.
  // (A waking thread is late by the process's timer slack: apply_realtime lowers it.)
  void sleep_until_ns(TimeNs t_ns) override {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(t_ns / kNsPerSecond);
    ts.tv_nsec = static_cast<long>(t_ns % kNsPerSecond);
    // A signal (SIGINT) interrupts the sleep; the loop then checks its stop flag.
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  }
};

}  // namespace strapdown
