#include "components/set_reset_sequencer/set_reset_sequencer.hpp"

#include <cmath>

namespace strapdown {
namespace {
Eigen::Vector3d mag_vector(const AdcFrame& frame) {
  return {static_cast<double>(frame.mag_counts[0]), static_cast<double>(frame.mag_counts[1]),
          static_cast<double>(frame.mag_counts[2])};
}
TimeNs us_to_ns(double us) { return static_cast<TimeNs>(std::llround(us * 1e3)); }
}  // namespace

SetResetSequencer::SetResetSequencer(const SetResetConfig& set_reset, const MagConfig& mag, SensorPort& sensor,
                                     ClockPort& clock, MeasurementQueue& out)
    : sensor_(sensor),
      clock_(clock),
      out_(out),
      set_settle_ns_(us_to_ns(set_reset.set_settle_us)),
      reset_settle_ns_(us_to_ns(set_reset.reset_settle_us)),
      cycle_period_ns_(us_to_ns(set_reset.cycle_period_ms * 1e3)),
      offset_filter_tau_s_(set_reset.offset_filter_tau_s),
      drift_limit_counts_(set_reset.offset_drift_limit_mG * 1e-3 * mag_counts_per_gauss(mag)),
      counts_per_G_(mag_counts_per_gauss(mag)) {}

void SetResetSequencer::run(const FrameContext& /*frame*/) {
  const TimeNs now_ns = clock_.now_ns();
  // A full cycle is due by time, or because none has succeeded yet (no offset to correct with).
  // Time behind the last cycle's start means the clock went backward: cycle now rather than
  // coast on set-only readings until the old schedule comes round again.
  if (cycle_pending_ || !offset_known_ || now_ns >= next_cycle_ns_ || now_ns < last_cycle_start_ns_) {
    full_cycle(now_ns);
  } else {
    set_only_reading(now_ns);
  }
}

// SET pulse -> settle -> sample -> RESET pulse -> settle -> sample -> compute. The settle waits
// are tens of microseconds, so the whole cycle runs inside one minor frame and the set and reset
// conversions see the same field; each state is still explicit so a fault can name where it hit.
void SetResetSequencer::full_cycle(TimeNs start_ns) {
  SetResetMeasurement m;
  TimeNs set_time_ns = 0;
  TimeNs reset_time_ns = 0;
  state_ = State::kSetPulse;
  while (state_ != State::kIdle) {
    switch (state_) {
      case State::kSetPulse:
        if (!sensor_.pulse_strap(StrapPulse::kSet)) return fault(flag::kStrapFault, start_ns);
        state_ = State::kSetSettle;
        break;
      case State::kSetSettle:
        clock_.sleep_until_ns(clock_.now_ns() + set_settle_ns_);
        state_ = State::kSetSample;
        break;
      case State::kSetSample:
        set_time_ns = clock_.now_ns();
        if (!sensor_.read_adc(m.set_frame)) return fault(flag::kAdcFault, start_ns);
        state_ = State::kResetPulse;
        break;
      case State::kResetPulse:
        if (!sensor_.pulse_strap(StrapPulse::kReset)) return fault(flag::kStrapFault, start_ns);
        state_ = State::kResetSettle;
        break;
      case State::kResetSettle:
        clock_.sleep_until_ns(clock_.now_ns() + reset_settle_ns_);
        state_ = State::kResetSample;
        break;
      case State::kResetSample:
        reset_time_ns = clock_.now_ns();
        if (!sensor_.read_adc(m.reset_frame)) return fault(flag::kAdcFault, start_ns);
        state_ = State::kCompute;
        break;
      case State::kCompute: {
        const Eigen::Vector3d set_counts = mag_vector(m.set_frame);
        const Eigen::Vector3d reset_counts = mag_vector(m.reset_frame);
        // eq. 7: Vset - Vreset = 2*S*H; the offset Vos is what the two share.
        m.field_counts = 0.5 * (set_counts - reset_counts);
        m.offset_counts = 0.5 * (set_counts + reset_counts);
        m.time_ns = set_time_ns + (reset_time_ns - set_time_ns) / 2;
        m.full_cycle = true;
        track_offset(m.offset_counts, m.time_ns);
        sticky_faults_ &= ~(flag::kStrapFault | flag::kAdcFault);
        m.tracked_offset_counts = tracked_offset_counts_;
        m.flags = sticky_faults_;
        ++counters_.cycle_count;
        cycle_pending_ = false;
        // Anchor on the cycle's start so the period does not creep by the settle time.
        next_cycle_ns_ = start_ns + cycle_period_ns_ - cycle_period_ns_ / 100;
        last_cycle_start_ns_ = start_ns;
        out_.push(m);
        state_ = State::kIdle;
        break;
      }
      case State::kIdle:
        break;
    }
  }
}

// Between full cycles the strap stays in its RESET orientation: Vreset = -S*H + Vos, so the field
// is (tracked Vos - Vreset), corrected by the offset the last cycles measured.
void SetResetSequencer::set_only_reading(TimeNs now_ns) {
  SetResetMeasurement m;
  if (!sensor_.read_adc(m.reset_frame)) return fault(flag::kAdcFault, now_ns);
  m.set_frame = m.reset_frame;
  m.time_ns = clock_.now_ns();
  m.field_counts = tracked_offset_counts_ - mag_vector(m.reset_frame);
  m.offset_counts = tracked_offset_counts_;
  m.tracked_offset_counts = tracked_offset_counts_;
  m.full_cycle = false;
  m.flags = sticky_faults_;
  out_.push(m);
}

// A fault returns the machine to its first state and is published at once as a flagged
// measurement, so the downstream heading goes invalid in this frame rather than going stale.
void SetResetSequencer::fault(FlagWord which, TimeNs now_ns) {
  if (which == flag::kStrapFault) ++counters_.strap_fault_count;
  if (which == flag::kAdcFault) ++counters_.adc_fault_count;
  sticky_faults_ |= which;
  state_ = State::kIdle;
  cycle_pending_ = true;
  SetResetMeasurement m;
  m.time_ns = now_ns;
  m.tracked_offset_counts = tracked_offset_counts_;
  m.flags = sticky_faults_;
  out_.push(m);
}

void SetResetSequencer::track_offset(const Eigen::Vector3d& offset_counts, TimeNs now_ns) {
  if (!offset_known_) {
    tracked_offset_counts_ = offset_counts;
    reference_offset_counts_ = offset_counts;
    offset_known_ = true;
  } else {
    const double dt_s = std::max(0.0, to_seconds(now_ns - last_track_ns_));
    const double alpha = offset_filter_tau_s_ <= 0.0 ? 1.0 : dt_s / (offset_filter_tau_s_ + dt_s);
    tracked_offset_counts_ += alpha * (offset_counts - tracked_offset_counts_);
  }
  last_track_ns_ = now_ns;
  const double drift_counts = (tracked_offset_counts_ - reference_offset_counts_).cwiseAbs().maxCoeff();
  if (drift_counts > drift_limit_counts_) {
    sticky_faults_ |= flag::kOffsetDrift;
  } else {
    sticky_faults_ &= ~flag::kOffsetDrift;
  }
}

}  // namespace strapdown
