// What the cyclic executive runs: one component's work for one minor frame.
#pragma once

#include <cstdint>
#include <limits>

#include "interfaces/clock_port.hpp"

namespace strapdown {

struct FrameContext {
  std::uint64_t frame_index = 0;  // counts minor frames since start
  TimeNs frame_time_ns = 0;       // scheduled start of this frame on the schedule clock
  double frame_period_s = 0.01;
};

// wake_up_ns() when the task has nothing left to do in this frame.
inline constexpr TimeNs kNoWakeUp = std::numeric_limits<TimeNs>::min();

class Runnable {
 public:
  virtual ~Runnable() = default;
  virtual void run(const FrameContext& frame) = 0;
  // A task whose work in a frame must wait on the hardware (a strap's settle time) does not wait
  // itself: run() returns at the wait and this names the schedule-clock time to resume at. The
  // executive sleeps until then and calls run() again in the same frame, so a wait costs a
  // timer wake-up, not a spinning core. kNoWakeUp: the frame's work is done.
  virtual TimeNs wake_up_ns() const { return kNoWakeUp; }
};

// One task's whole frame, sleeping on `clock` through its wake-ups: what the executive does, for
// the tools and tests that drive a component without one.
inline void run_through_wake_ups(Runnable& task, const FrameContext& frame, ClockPort& clock) {
  task.run(frame);
  for (TimeNs wake_ns = task.wake_up_ns(); wake_ns != kNoWakeUp; wake_ns = task.wake_up_ns()) {
    clock.sleep_until_ns(wake_ns);
    task.run(frame);
  }
}

}  // namespace strapdown
