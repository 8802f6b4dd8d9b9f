// set_reset_sequencer: the application note's set/reset offset cancellation (eqs. 5-7) as an
// explicit state machine driving the strap and the ADC through the sensor port.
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
    kIdle,         // first state; a fault returns here
    kSetPulse,
    kSetSettle,
    kSetSample,
    kResetPulse,
    kResetSettle,
    kResetSample,
    kCompute,
  };

  // Its config: [set_reset], and [mag] for counts per gauss.
  SetResetSequencer(const SetResetConfig& set_reset, const MagConfig& mag, SensorPort& sensor, ClockPort& clock,
                    MeasurementQueue& out);

  void run(const FrameContext& frame) override;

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
  void full_cycle(TimeNs now_ns);
  void set_only_reading(TimeNs now_ns);
  void fault(FlagWord which, TimeNs now_ns);
  void track_offset(const Eigen::Vector3d& offset_counts, TimeNs now_ns);

  // Subscriptions and publications
  SensorPort& sensor_;
  ClockPort& clock_;
  MeasurementQueue& out_;

  // Configuration, fixed at construction
  TimeNs set_settle_ns_;
  TimeNs reset_settle_ns_;
  TimeNs cycle_period_ns_;
  double offset_filter_tau_s_;
  double drift_limit_counts_;
  double counts_per_G_;

  State state_ = State::kIdle;
  TimeNs next_cycle_ns_ = 0;
  TimeNs last_cycle_start_ns_ = 0;
  bool cycle_pending_ = true;        // the next run starts a full cycle regardless of time
  bool offset_known_ = false;
  Eigen::Vector3d tracked_offset_counts_{0, 0, 0};
  Eigen::Vector3d reference_offset_counts_{0, 0, 0};  // the first offset after start
  TimeNs last_track_ns_ = 0;
  FlagWord sticky_faults_ = 0;       // held until a clean full cycle
  Counters counters_{};
};

}  // namespace strapdown
