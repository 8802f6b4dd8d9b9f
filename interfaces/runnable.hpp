// What the cyclic executive runs: one component's work for one minor frame.
#pragma once

#include <cstdint>

#include "interfaces/clock_port.hpp"

namespace strapdown {

struct FrameContext {
  std::uint64_t frame_index = 0;  // counts minor frames since start
  TimeNs frame_time_ns = 0;       // scheduled start of this frame on the schedule clock
  double frame_period_s = 0.01;
};

class Runnable {
 public:
  virtual ~Runnable() = default;
  virtual void run(const FrameContext& frame) = 0;
};

}  // namespace strapdown
