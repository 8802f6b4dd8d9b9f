// Clock port: the schedule's notion of time. Linux implements it with CLOCK_MONOTONIC and
// clock_nanosleep on absolute times; the simulator and replay implement it with a clock that
// advances only when asked, which is what makes a replay deterministic.
#pragma once

#include <cstdint>

#include "interfaces/units.hpp"

namespace strapdown {

using TimeNs = std::int64_t;  // nanoseconds on the port's own time base

inline double to_seconds(TimeNs t_ns) { return static_cast<double>(t_ns) * 1e-9; }
inline TimeNs from_seconds(double t_s) { return static_cast<TimeNs>(t_s * 1e9 + (t_s >= 0 ? 0.5 : -0.5)); }

class ClockPort {
 public:
  virtual ~ClockPort() = default;
  virtual TimeNs now_ns() = 0;
  // Returns at or after t_ns (immediately when t_ns has passed).
  virtual void sleep_until_ns(TimeNs t_ns) = 0;
};

}  // namespace strapdown
