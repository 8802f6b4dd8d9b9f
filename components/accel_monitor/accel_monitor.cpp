#include "components/accel_monitor/accel_monitor.hpp"

#include <cmath>

namespace strapdown {

AccelMonitor::AccelMonitor(const MonitorConfig& config, SolutionQueue& in, SolutionQueue& out)
    : in_(in),
      out_(out),
      gates_(config),
      hold_ns_(from_seconds(config.hold_time_s)) {}

void AccelMonitor::run(const FrameContext& /*frame*/) {
  // Amended in place in the input queue and copied once, into the next.
  AttitudeSolution* solution = in_.front_latest();
  if (solution == nullptr) return;  // attitude_heading always publishes; nothing to gate
  assess(*solution);
  out_.push(*solution);
  in_.pop_front();
}

void AccelMonitor::assess(AttitudeSolution& s) {
  if (!started_) {
    // At start-up nothing has been quiet for the hold time yet.
    started_ = true;
    last_disturbed_ns_ = last_tilt_disturbed_ns_ = s.time_ns;
  }
  // Judged on the low-passed specific force; a rate not known yet is not a quiet rate.
  if (!gates_.accel_quiet(s.acc_filtered_g)) s.flags |= flag::kAccelGate;
  if (!gates_.turn_quiet(s.heading_rate_deg_s, s.dip_rate_deg_s, s.rates_known)) s.flags |= flag::kTurnGate;

  // Time going backward (a clock fault) restarts the holds from now rather than from a future
  // instant, which would hold the outputs invalid for as long as the jump.
  if (s.time_ns < last_disturbed_ns_) last_disturbed_ns_ = s.time_ns;
  if (s.time_ns < last_tilt_disturbed_ns_) last_tilt_disturbed_ns_ = s.time_ns;
  const FlagWord disturbing = flag::kHeadingInvalidating & ~flag::kHoldOff;
  if (s.flags & disturbing) {
    last_disturbed_ns_ = s.time_ns;
  } else if (s.time_ns - last_disturbed_ns_ < hold_ns_) {
    s.flags |= flag::kHoldOff;
  }
  // The attitude's own hold: only what touches the tilt restarts it (a magnetic disturbance
  // does not). Its hold-off is always inside the heading's, so kHoldOff already says it.
  bool tilt_held = false;
  if (s.flags & flag::kAttitudeInvalidating) {
    last_tilt_disturbed_ns_ = s.time_ns;
  } else {
    tilt_held = s.time_ns - last_tilt_disturbed_ns_ < hold_ns_;
  }
  s.attitude_valid = s.attitude_valid && (s.flags & flag::kAttitudeInvalidating) == 0 && !tilt_held;
  s.heading_valid = (s.flags & flag::kHeadingInvalidating) == 0;
  s.heading_true_valid = (s.flags & flag::kTrueHeadingInvalidating) == 0;
  ++counters_.assessed;
  if (s.flags & flag::kAccelGate) ++counters_.accel_gate;
  if (s.flags & flag::kTurnGate) ++counters_.turn_gate;
  if (s.flags & flag::kHoldOff) ++counters_.held_off;
  if (!s.heading_valid) ++counters_.heading_invalid;
  if (!s.attitude_valid) ++counters_.attitude_invalid;
}

}  // namespace strapdown
