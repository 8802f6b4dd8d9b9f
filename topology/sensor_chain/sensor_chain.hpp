// sensor_chain: the hardware chain alone -- sensor port -> set_reset_sequencer ->
// sensor_acquisition -- wired once for the tools that record samples rather than run the node
// (`strapdown simulate`, `strapdown record --sensors bridge:`, tools/figures). The node itself is
// wired by node_topology.
#pragma once

#include "components/sensor_acquisition/sensor_acquisition.hpp"
#include "components/set_reset_sequencer/set_reset_sequencer.hpp"
#include <cmath>

#include "interfaces/flags.hpp"
#include "interfaces/queues.hpp"
#include "libraries/node_config/node_config.hpp"

namespace strapdown {

class SensorChain {
 public:
  SensorChain(const NodeConfig& config, SensorPort& sensor, ClockPort& clock)
      : clock_(clock),
        sequencer_(config.set_reset, config.mag, sensor, clock, measurements_),
        acquisition_(config.mag, config.acc, config.temp, config.attitude, &measurements_, nullptr, samples_, nullptr,
                     config.gyro) {}
  SensorChain(const SensorChain&) = delete;
  SensorChain& operator=(const SensorChain&) = delete;

  // One frame of both components (the strap's settle times as sleeps on the clock, as the
  // executive does); false when no sample came out of it.
  bool step(const FrameContext& frame, SensorSample& out) {
    run_through_wake_ups(sequencer_, frame, clock_);
    acquisition_.run(frame);
    return samples_.pop(out);
  }

  // One frame for a recording in the replay contract (sensors.csv): as step(), and what the frame
  // did not measure is NaN, not the last good value acquisition re-sends flagged -- a recording's
  // reader re-validates the numbers and would take a repeated value as new (its `flags` column is
  // read only on request). A strap or ADC fault voids the field; an ADC fault also the specific
  // force and the rate (one conversion holds every channel); no sample at all voids everything.
  bool step_for_recording(const FrameContext& frame, SensorSample& out) {
    if (!step(frame, out)) return false;
    const double nan = std::nan("");
    const FlagWord f = out.flags;
    if ((f & (flag::kStrapFault | flag::kAdcFault | flag::kNoSample)) != 0) out.mag_G.setConstant(nan);
    if ((f & (flag::kAdcFault | flag::kNoSample)) != 0) {
      out.acc_g.setConstant(nan);
      out.gyro_dps.setConstant(nan);
      out.tilt_pitch_deg = nan;
      out.tilt_roll_deg = nan;
    }
    return true;
  }

  const SetResetSequencer& sequencer() const { return sequencer_; }

 private:
  ClockPort& clock_;
  MeasurementQueue measurements_;
  SampleQueue samples_;
  SetResetSequencer sequencer_;
  SensorAcquisition acquisition_;
};

}  // namespace strapdown
