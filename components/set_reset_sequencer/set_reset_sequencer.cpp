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
      cycle_every_frames_(static_cast<std::uint32_t>(std::max(1, set_reset.cycle_every_frames))),
      offset_filter_tau_s_(set_reset.offset_filter_tau_s),
      drift_limit_counts_(set_reset.offset_drift_limit_mG * 1e-3 * mag_counts_per_gauss(mag)),
      counts_per_G_(mag_counts_per_gauss(mag)) {}

void SetResetSequencer::run(const FrameContext& /*frame*/) {
  wake_up_ns_ = kNoWakeUp;
  if (state_ == State::kIdle) {
    start_frame();
  } else {
    advance();
  }
}

// The schedule counts frames, not clock time, so a clock that jumps neither hastens nor delays a
// cycle. A full cycle is due every cycle_every_frames frames, or because none has succeeded yet
// (no offset to correct with), or after a fault.
void SetResetSequencer::start_frame() {
  if (frames_since_cycle_ < cycle_every_frames_) ++frames_since_cycle_;
  if (!cycle_pending_ && offset_known_ && frames_since_cycle_ < cycle_every_frames_) {
    single_reading();
    return;
  }
  cycle_ = SetResetMeasurement{};
  // A SET pulse fired in the future means the clock went backward since: its settle cannot be
  // judged, so pulse again.
  state_ = strap_set_ && clock_.now_ns() >= set_pulse_ns_ ? State::kSetSettle : State::kSetPulse;
  advance();
}

// SET (settle) -> sample -> RESET pulse -> settle -> sample -> compute -> SET pulse for the next
// cycle. The strap is left SET at the end of every cycle, so the next cycle's SET conversion
// comes after a whole frame of settling and starts at once: a normal cycle has one wait, after
// the RESET pulse, and the two conversions are one settle time apart. Each wait returns with a
// wake-up; the executive calls run() again at that time and the machine goes on from its state.
void SetResetSequencer::advance() {
  for (;;) {
    switch (state_) {
      case State::kSetPulse:
        if (!sensor_.pulse_strap(StrapPulse::kSet)) return fault(flag::kStrapFault, clock_.now_ns());
        set_pulse_ns_ = clock_.now_ns();
        strap_set_ = true;
        state_ = State::kSetSettle;
        break;
      case State::kSetSettle: {
        const TimeNs now_ns = clock_.now_ns();
        if (now_ns < set_pulse_ns_ + set_settle_ns_) {
          wake_up_ns_ = set_pulse_ns_ + set_settle_ns_;
          return;
        }
        set_time_ns_ = now_ns;
        state_ = State::kSetSample;
        break;
      }
      case State::kSetSample:
        if (!sensor_.read_adc(cycle_.set_frame)) return fault(flag::kAdcFault, set_time_ns_);
        state_ = State::kResetPulse;
        break;
      case State::kResetPulse:
        strap_set_ = false;  // whatever the driver says, the strap's state is no longer known SET
        if (!sensor_.pulse_strap(StrapPulse::kReset)) return fault(flag::kStrapFault, clock_.now_ns());
        reset_pulse_ns_ = clock_.now_ns();
        state_ = State::kResetSettle;
        break;
      case State::kResetSettle: {
        const TimeNs now_ns = clock_.now_ns();
        if (now_ns < reset_pulse_ns_ + reset_settle_ns_) {
          wake_up_ns_ = reset_pulse_ns_ + reset_settle_ns_;
          return;
        }
        reset_time_ns_ = now_ns;
        state_ = State::kResetSample;
        break;
      }
      case State::kResetSample:
        if (!sensor_.read_adc(cycle_.reset_frame)) return fault(flag::kAdcFault, reset_time_ns_);
        state_ = State::kCompute;
        break;
      case State::kCompute: {
        SetResetMeasurement& m = cycle_;
        const Eigen::Vector3d set_counts = mag_vector(m.set_frame);
        const Eigen::Vector3d reset_counts = mag_vector(m.reset_frame);
        // eq. 7: Vset - Vreset = 2*S*H; the offset Vos is what the two share.
        m.field_counts = 0.5 * (set_counts - reset_counts);
        m.offset_counts = 0.5 * (set_counts + reset_counts);
        // The sample's time: halfway between the starts of the two conversions it is made of.
        m.time_ns = set_time_ns_ + (reset_time_ns_ - set_time_ns_) / 2;
        m.full_cycle = true;
        cycle_offset_counts_ = m.offset_counts;
        track_offset(m.offset_counts, m.time_ns);
        sticky_faults_ &= ~(flag::kStrapFault | flag::kAdcFault);
        m.tracked_offset_counts = tracked_offset_counts_;
        ++counters_.cycle_count;
        cycle_pending_ = false;
        frames_since_cycle_ = 0;
        state_ = State::kArmSet;
        break;
      }
      case State::kArmSet:
        // This cycle's measurement is sound whatever happens now, but the readings until the next
        // cycle need the strap SET: a failed pulse is flagged with it, and the next frame cycles.
        if (sensor_.pulse_strap(StrapPulse::kSet)) {
          set_pulse_ns_ = clock_.now_ns();
          strap_set_ = true;
        } else {
          ++counters_.strap_fault_count;
          sticky_faults_ |= flag::kStrapFault;
          cycle_pending_ = true;
        }
        cycle_.flags = sticky_faults_;
        out_.push(cycle_);
        state_ = State::kIdle;
        return;
      case State::kIdle:
        return;
    }
  }
}

// Between full cycles the strap stays SET (pulsed at the end of the last cycle): Vset = S*H + Vos,
// so the field is Vset - Vos with the offset the last cycle measured. One conversion, no pulse,
// no wait. The last cycle's offset, not the low-passed one: it is at most N frames old, where the
// low-pass lags a temperature ramp by its time constant (5 s by default).
void SetResetSequencer::single_reading() {
  SetResetMeasurement m;
  m.time_ns = clock_.now_ns();
  if (!sensor_.read_adc(m.set_frame)) return fault(flag::kAdcFault, m.time_ns);
  m.reset_frame = m.set_frame;
  m.field_counts = mag_vector(m.set_frame) - cycle_offset_counts_;
  m.offset_counts = cycle_offset_counts_;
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
  wake_up_ns_ = kNoWakeUp;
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
