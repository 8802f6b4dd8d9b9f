#include "components/accel_monitor/accel_monitor.hpp"

#include <algorithm>
#include <cmath>

namespace strapdown {

AccelMonitor::AccelMonitor(const MonitorConfig& config, SolutionQueue& in, SolutionQueue& out)
    : in_(in),
      out_(out),
      gates_(config),
      accel_threshold_g_(config.accel_threshold_g),
      accel_roughness_g_(config.accel_roughness_g),
      accel_average_s_(config.accel_average_s),
      hold_ns_(from_seconds(config.hold_time_s)) {}

void AccelMonitor::run(const FrameContext& /*frame*/) {
  // Amended in place in the input queue and copied once, into the next.
  AttitudeSolution* solution = in_.front_latest();
  if (solution == nullptr) return;  // attitude_heading always publishes; nothing to gate
  assess(*solution);
  out_.push(*solution);
  in_.pop_front();
}

namespace {
// A load above the threshold held this long is not a gust's crest (in the cruise profile's chop
// none lasted 0.3 s) but a sustained one -- a take-off run's 0.25 g is |a| = 1.031 g, which the
// window's mean reaches only 3.6 s later.
constexpr double kSustainedExcess_s = 0.3;
}  // namespace

bool AccelMonitor::accel_quiet(const AttitudeSolution& s) {
  const double excess_g = s.acc_filtered_g.norm() - 1.0;
  const double dt_s = to_seconds(s.time_ns - last_time_ns_);
  last_time_ns_ = s.time_ns;
  if (!(std::abs(excess_g) <= accel_threshold_g_)) {
    if (excess_since_ns_ < 0 || s.time_ns < excess_since_ns_) excess_since_ns_ = s.time_ns;
  } else {
    excess_since_ns_ = -1;
  }
  const bool sustained_excess = excess_since_ns_ >= 0 && to_seconds(s.time_ns - excess_since_ns_) >= kSustainedExcess_s;
  // Start again where the window would mix what it should not: before the rates are known
  // (start-up, a gap: the low-passed force is still settling from its first sample), after a
  // time step backwards or longer than the window, or on a value that is not finite.
  if (!std::isfinite(excess_g) || !s.rates_known || dt_s < 0.0 || dt_s > accel_average_s_) {
    sum_w_ = sum_x_g_ = sum_xx_g2_ = 0.0;
    return std::isfinite(excess_g) && std::abs(excess_g) <= accel_threshold_g_;
  }
  // e^(-dt/T) to first order, T / (T + dt): a division, not an exp, per sample (as the AHRS's
  // low-passes); the window is 5 % longer at 10 Hz, the same at 100 Hz and above.
  const double decay = accel_average_s_ / (accel_average_s_ + dt_s);
  sum_w_ = sum_w_ * decay + 1.0;
  sum_x_g_ = sum_x_g_ * decay + excess_g;
  sum_xx_g2_ = sum_xx_g2_ * decay + excess_g * excess_g;
  const double mean_g = sum_x_g_ / sum_w_;
  const double variance_g2 = std::max(0.0, sum_xx_g2_ / sum_w_ - mean_g * mean_g);
  return !sustained_excess && std::abs(mean_g) <= accel_threshold_g_ &&
         variance_g2 <= accel_roughness_g_ * accel_roughness_g_;
}

void AccelMonitor::assess(AttitudeSolution& s) {
  if (!started_) {
    // At start-up nothing has been quiet for the hold time yet.
    started_ = true;
    last_disturbed_ns_ = last_tilt_disturbed_ns_ = s.time_ns;
  }
  // Judged on the low-passed specific force; a rate not known yet is not a quiet rate.
  if (!accel_quiet(s)) s.flags |= flag::kAccelGate;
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
