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
      : sequencer_(config.set_reset, config.mag, sensor, clock, measurements_),
        acquisition_(config.mag, config.acc, config.temp, config.attitude, &measurements_, nullptr, samples_, nullptr,
                     config.gyro) {}
  SensorChain(const SensorChain&) = delete;
  SensorChain& operator=(const SensorChain&) = delete;

  // One frame of both components; false when no sample came out of it.
  bool step(const FrameContext& frame, SensorSample& out) {
    sequencer_.run(frame);
    acquisition_.run(frame);
    return samples_.pop(out);
  }

 private:
  MeasurementQueue measurements_;
  SampleQueue samples_;
  SetResetSequencer sequencer_;
  SensorAcquisition acquisition_;
};

}  // namespace strapdown
