// set_reset_sequencer: the application note's set/reset offset cancellation (eqs. 5-7) as an
// explicit state machine driving the strap and the ADC through the sensor port. It never waits:
// a settle time is a wake-up the executive schedules (Runnable::wake_up_ns).
#pragma once

#include <cstdint>

#include "libraries/node_config/node_config.hpp"
#include "interfaces/clock_port.hpp"
#include "interfaces/messages.hpp"
#include "interfaces/runnable.hpp"
#include "interfaces/sensor_port.hpp"
#include "interfaces/queues.hpp"

namespace strapdown {

class SetResetSequencer final : public Runnable {
 public:
  enum class State : std::uint8_t {
    kIdle,         // first state; a fault returns here; a frame's work ends here
    kSetPulse,     // only when the strap is not already SET (start-up, after a fault)
    kSetSettle,    // normally over already: the SET pulse fired at the end of the last cycle
    kSetSample,
    kResetPulse,
    kResetSettle,  // the one wait of a normal cycle: a wake-up
    kResetSample,
    kCompute,
    kArmSet,       // SET pulse for the next cycle and the readings between; then publish
  };

  // Its config: [set_reset], and [mag] for counts per gauss. `clock` must be the clock the
  // executive sleeps on (the schedule clock): wake-up times are on it.
  SetResetSequencer(const SetResetConfig& set_reset, const MagConfig& mag, SensorPort& sensor, ClockPort& clock,
                    MeasurementQueue& out);

  // Starts a frame's work (from kIdle) or resumes it after a wake-up.
  void run(const FrameContext& frame) override;
  TimeNs wake_up_ns() const override { return wake_up_ns_; }

  State state() const { return state_; }
  // Tracked sensor + amplifier offset, expressed as the field it would fake, milligauss.
  Eigen::Vector3d tracked_offset_mG() const { return tracked_offset_counts_ / counts_per_G_ * kMgPerGauss; }
  bool offset_known() const { return offset_known_; }
  // Telemetry (the one shape every component has: a Counters struct, counters()).
  struct Counters {
    std::uint32_t strap_fault_count = 0;  // strap pulses the driver reported failed
    std::uint32_t adc_fault_count = 0;    // conversions that failed
    std::uint32_t cycle_count = 0;        // full set/reset cycles completed
  };
  const Counters& counters() const { return counters_; }

 private:
  void start_frame();
  void advance();
  void single_reading();
  void fault(FlagWord which, TimeNs now_ns);
  void track_offset(const Eigen::Vector3d& offset_counts, TimeNs now_ns);

  // Subscriptions and publications
  SensorPort& sensor_;
  ClockPort& clock_;
  MeasurementQueue& out_;

  // Configuration, fixed at construction
  TimeNs set_settle_ns_;
  TimeNs reset_settle_ns_;
  std::uint32_t cycle_every_frames_;
  double offset_filter_tau_s_;
  double drift_limit_counts_;
  double counts_per_G_;

  State state_ = State::kIdle;
  TimeNs wake_up_ns_ = kNoWakeUp;
  SetResetMeasurement cycle_{};      // the full cycle in progress (it spans a wake-up)
  TimeNs set_time_ns_ = 0;           // start of the cycle's SET conversion
  TimeNs reset_time_ns_ = 0;         // start of its RESET conversion
  TimeNs reset_pulse_ns_ = 0;
  bool strap_set_ = false;           // the strap is in its SET orientation, pulsed at set_pulse_ns_
  TimeNs set_pulse_ns_ = 0;
  std::uint32_t frames_since_cycle_ = 0;
  bool cycle_pending_ = true;        // the next frame runs a full cycle whatever the count
  bool offset_known_ = false;
  Eigen::Vector3d cycle_offset_counts_{0, 0, 0};     // the last full cycle's, used until the next
  Eigen::Vector3d tracked_offset_counts_{0, 0, 0};   // low-passed: status and the drift check
  Eigen::Vector3d reference_offset_counts_{0, 0, 0};  // the first offset after start
  TimeNs last_track_ns_ = 0;
  FlagWord sticky_faults_ = 0;       // held until a clean full cycle
  Counters counters_{};
};

}  // namespace strapdown
