// sensor_chain: the hardware chain alone -- sensor port -> set_reset_sequencer ->
// sensor_acquisition -- wired once for the tools that record samples rather than run the node
// (`strapdown simulate`, tools/figures). The node itself is wired by node_topology.
#pragma once

#include "components/sensor_acquisition/sensor_acquisition.hpp"
#include "components/set_reset_sequencer/set_reset_sequencer.hpp"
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

 private:
  ClockPort& clock_;
  MeasurementQueue measurements_;
  SampleQueue samples_;
  SetResetSequencer sequencer_;
  SensorAcquisition acquisition_;
};

}  // namespace strapdown
