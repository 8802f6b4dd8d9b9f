// node_topology: the one place that wires the node. Construct -> configure -> start, all at
// start-up; afterwards the executive runs and nothing allocates.
//
//   sensor port -> set_reset_sequencer -> sensor_acquisition -> attitude_heading
//                    (or a recorded sensors.csv -> sensor_acquisition)
//   attitude_heading -> geomagnetic_monitor -> accel_monitor -> [status collector] -> output_publisher -> sinks
//                         (model + position port)
#pragma once

#include <optional>

#include "components/accel_monitor/accel_monitor.hpp"
#include "components/attitude_heading/attitude_heading.hpp"
#include "executive/cyclic_executive/cyclic_executive.hpp"
#include "libraries/geomagnetic_model/geomagnetic_model.hpp"
#include "components/geomagnetic_monitor/geomagnetic_monitor.hpp"
#include "libraries/node_config/node_config.hpp"
#include "components/output_publisher/output_publisher.hpp"
#include "components/sensor_acquisition/sensor_acquisition.hpp"
#include "components/set_reset_sequencer/set_reset_sequencer.hpp"
#include "components/calibration_store/calibration_store.hpp"
#include "interfaces/calibration.hpp"
#include "interfaces/node_status.hpp"
#include "interfaces/position_port.hpp"

namespace strapdown {

struct TopologyPorts {
  SensorPort* sensor = nullptr;              // the hardware chain (simulated or real)
  PhysicalSamplePort* recording = nullptr;   // or a recording in physical units
  ClockPort* schedule = nullptr;
  ClockPort* timer = nullptr;
  const CalibrationSource* calibration = nullptr;  // identity when null
  // When set: the calibration source (wins over `calibration`), and its between-frames swap runs
  // as the first task of every frame, so a frame never sees half of a new calibration.
  CalibrationStore* calibration_store = nullptr;
  // Loaded at start-up by the caller; null: no declination and no field checks (kNoPosition).
  const GeomagneticModel* geomagnetic_model = nullptr;
  PositionPort* position = nullptr;          // null: the configured [position]
};

class NodeTopology {
 public:
  NodeTopology(const NodeConfig& config, const TopologyPorts& ports);
  NodeTopology(const NodeTopology&) = delete;
  NodeTopology& operator=(const NodeTopology&) = delete;

  bool add_sink(SolutionSinkPort& sink, int divisor) { return publisher_.add_sink(sink, divisor); }
  CyclicExecutive& executive() { return executive_; }
  const NodeStatus& status() const { return status_; }
  const AttitudeSolution& latest() const { return publisher_.latest(); }
  const SetResetSequencer* sequencer() const { return sequencer_ ? &*sequencer_ : nullptr; }
  const GeomagneticMonitor& geomagnetic_monitor() const { return geomagnetic_; }
  const SensorSample& latest_sample() const { return attitude_.last_sample(); }  // raw, for calibration

 private:
  // Gathers the counters of every part into the status message, once per frame.
  class StatusCollector final : public Runnable {
   public:
    explicit StatusCollector(NodeTopology& node) : node_(node) {}
    void run(const FrameContext& frame) override;

   private:
    NodeTopology& node_;
  };

  NodeConfig config_;
  IdentityCalibration identity_calibration_;
  MeasurementQueue measurement_queue_;
  SampleQueue sample_queue_;
  SolutionQueue attitude_queue_;
  SolutionQueue geomagnetic_queue_;
  SolutionQueue monitor_queue_;
  FixedPositionPort configured_position_;
  NodeStatus status_;
  std::optional<SetResetSequencer> sequencer_;
  SensorAcquisition acquisition_;
  AttitudeHeading attitude_;
  GeomagneticMonitor geomagnetic_;
  AccelMonitor monitor_;
  StatusCollector collector_;
  OutputPublisher publisher_;
  CyclicExecutive executive_;
};

}  // namespace strapdown
