// node_topology: the one place that wires the node -- every queue, every component, every task,
// the CAN ones included. Construct -> configure -> start, all at start-up; afterwards the
// executive runs and nothing allocates. Callers (the command line, tests, benchmarks) only choose
// the ports.
//
//   sensor port -> set_reset_sequencer -> sensor_acquisition -> attitude_heading
//                    (or a recorded sensors.csv -> sensor_acquisition)
//   attitude_heading -> geomagnetic_monitor -> accel_monitor -> ahrs -> [status] -> output_publisher -> sinks
//                         (model + position port)                                  |
//   with a CAN port: output_publisher -> can_publisher (-> CAN port), can_node_services (CAN port ->
//   can_position_input, can_calibration_service <- taps of the raw sample, the published solution and
//   attitude_heading's compass heading before the swing deviation)
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "components/accel_monitor/accel_monitor.hpp"
#include "components/ahrs/ahrs.hpp"
#include "components/attitude_heading/attitude_heading.hpp"
#include "components/calibration_store/calibration_store.hpp"
#include "components/can_calibration_service/can_calibration_service.hpp"
#include "components/can_node_services/can_node_services.hpp"
#include "components/can_airspeed_input/can_airspeed_input.hpp"
#include "components/can_position_input/can_position_input.hpp"
#include "components/can_publisher/can_publisher.hpp"
#include "components/geomagnetic_monitor/geomagnetic_monitor.hpp"
#include "components/latency_probe/latency_probe.hpp"
#include "components/output_publisher/output_publisher.hpp"
#include "components/sensor_acquisition/sensor_acquisition.hpp"
#include "components/set_reset_sequencer/set_reset_sequencer.hpp"
#include "executive/cyclic_executive/cyclic_executive.hpp"
#include "interfaces/calibration.hpp"
#include "interfaces/can_port.hpp"
#include "interfaces/node_status.hpp"
#include "interfaces/position_port.hpp"
#include "interfaces/queues.hpp"
#include "libraries/geomagnetic_model/geomagnetic_model.hpp"
#include "libraries/node_config/node_config.hpp"
#include "interfaces/service_port.hpp"
#include "components/service_heartbeat/service_heartbeat.hpp"

namespace strapdown {

// The CAN side. Profile and node ID come from the config's [can] section.
struct CanTopologyPorts {
  CanPort* port = nullptr;        // null: the node has no CAN side
  int output_divisor = 1;         // the publisher runs every Nth frame (its tick: N frame periods)
  // CANaerospace: GPS position/height and UTC from the bus are the geomagnetic monitor's
  // position port (the configured [position] until the first fix); `position` below is unused.
  bool gps_position = false;
  bool measure_latency = false;   // wrap the publisher in a LatencyProbe (sample -> write())
  // The bus's true airspeed (CANaerospace 316, CAN-FIX 397) feeds the AHRS. false: it is consumed and
  // counted only -- the node's sensors are simulated or recorded, and an airspeed on the bus now
  // belongs to some other flight than the one they describe.
  bool airspeed_to_ahrs = true;
};

struct TopologyPorts {
  SensorPort* sensor = nullptr;              // the hardware chain (simulated or real)
  PhysicalSamplePort* recording = nullptr;   // or a recording in physical units
  ClockPort* schedule = nullptr;
  ClockPort* timer = nullptr;
  const CalibrationSource* calibration = nullptr;  // identity when null
  // When set: the calibration source (wins over `calibration`), and its between-frames swap runs
  // as the first task of every frame, so a frame never sees half of a new calibration. It is
  // also where calibration over CAN commits.
  CalibrationStore* calibration_store = nullptr;
  // Loaded at start-up by the caller; null: no declination and no field checks (kNoPosition).
  const GeomagneticModel* geomagnetic_model = nullptr;
  PositionPort* position = nullptr;          // null: the configured [position]
  // The true airspeed for the AHRS; null: the bus's (CANaerospace 316, CAN-FIX 397) when there is
  // a CAN port, else ahrs.airspeed_kt alone.
  AirspeedPort* airspeed = nullptr;
  CanTopologyPorts can;
  // The service manager (systemd's notify protocol); null: no heartbeat task.
  ServicePort* service = nullptr;
  // The executive times the tasks against their budgets on every Nth frame (CyclicExecutive::
  // set_timing_every): 1, every frame, for the live node; replay samples.
  int budget_timing_every = 1;
};

// Every part's telemetry in one place (each component's Counters, the executive's, the queues'):
// the status message is gathered from it, the run summary prints it, tests assert on it.
// A part the wiring does not have reads zero.
struct NodeCounters {
  std::uint32_t overrun_count = 0;         // cyclic executive
  std::uint32_t frame_late_count = 0;
  std::uint32_t clock_jump_count = 0;
  std::uint32_t outage_count = 0;  // no frame started for more than two periods
  TimeNs longest_outage_ns = 0;
  std::uint32_t queue_overflow_count = 0;  // every queue and tap together
  SetResetSequencer::Counters sequencer{};
  SensorAcquisition::Counters acquisition{};
  GeomagneticMonitor::Counters geomagnetic{};
  AttitudeHeading::Counters attitude{};
  AccelMonitor::Counters monitor{};
  OutputPublisher::Counters output{};
  Ahrs::Counters ahrs{};
  CalibrationStore::Counters calibration_store{};
  CanPortCounters can_port{};
  CanPublisher::Counters can_publisher{};
  CanNodeServices::Counters can_node_services{};
  CanPositionInput::Counters can_position{};
  CanAirspeedInput::Counters can_airspeed{};
  CanCalibrationService::Counters can_calibration{};
  ServiceHeartbeat::Counters heartbeat{};
};

class NodeTopology {
 public:
  NodeTopology(const NodeConfig& config, const TopologyPorts& ports);
  NodeTopology(const NodeTopology&) = delete;
  NodeTopology& operator=(const NodeTopology&) = delete;

  // The CAN IDs this wiring consumes from the bus (the receive filter of a SocketCAN port, opened
  // before the node is built): CANaerospace node service requests and the true airspeed (316),
  // and with the GPS input the position and UTC frames; CAN-FIX the true airspeed (397) and the
  // node-specific requests of every node (1761-2015).
  static std::span<const std::uint32_t> can_receive_ids(const NodeConfig& config, const CanTopologyPorts& can);

  bool add_sink(SolutionSinkPort& sink, int divisor) { return publisher_.add_sink(sink, divisor); }
  CyclicExecutive& executive() { return executive_; }
  const CyclicExecutive& executive() const { return executive_; }
  const NodeStatus& status() const { return status_; }
  NodeCounters counters() const;
  const AttitudeSolution& latest() const { return publisher_.latest(); }
  const SetResetSequencer* sequencer() const { return sequencer_ ? &*sequencer_ : nullptr; }
  const GeomagneticMonitor& geomagnetic_monitor() const { return geomagnetic_; }
  const Ahrs& ahrs() const { return ahrs_; }
  // The CAN side (null without a CAN port; calibration and GPS only with CANaerospace).
  CanPublisher* can_publisher() { return can_publisher_ ? &*can_publisher_ : nullptr; }
  const CanPublisher* can_publisher() const { return can_publisher_ ? &*can_publisher_ : nullptr; }
  const CanNodeServices* can_node_services() const { return node_services_ ? &*node_services_ : nullptr; }
  const CanCalibrationService* can_calibration() const { return calibration_service_ ? &*calibration_service_ : nullptr; }
  const CanPositionInput* can_position() const { return gps_ ? &*gps_ : nullptr; }
  const CanAirspeedInput* can_airspeed() const { return airspeed_ ? &*airspeed_ : nullptr; }
  bool can_airspeed_feeds_ahrs() const { return can_airspeed_feeds_ahrs_; }
  const LatencyProbe* can_latency() const { return latency_probe_ ? &*latency_probe_ : nullptr; }
  std::optional<can::Profile> can_profile() const { return can_profile_; }
  const ServiceHeartbeat* heartbeat() const { return heartbeat_ ? &*heartbeat_ : nullptr; }

 private:
  // Gathers the counters of every part into the status message, once per frame, just before
  // output_publisher (which adds this frame's flags and hands it to the sinks).
  class StatusCollector final : public Runnable {
   public:
    explicit StatusCollector(NodeTopology& node) : node_(node) {}
    void run(const FrameContext& frame) override;

   private:
    NodeTopology& node_;
  };

  // No copy of the NodeConfig is kept: each component copies its own sections at construction,
  // so the simulator's, the IIO ports' and the command line's settings never reach the node.
  CalibrationStore* calibration_store_;
  CanPort* can_port_;
  std::optional<can::Profile> can_profile_;  // set when the node has a CAN side
  bool calibration_over_can_;                // CANaerospace: the calibration service and its taps
  IdentityCalibration identity_calibration_;
  MeasurementQueue measurement_queue_;
  SampleQueue sample_queue_;
  SolutionQueue attitude_queue_;
  SolutionQueue geomagnetic_queue_;
  SolutionQueue monitor_queue_;
  SolutionQueue ahrs_queue_;
  RawSampleTapQueue raw_sample_tap_;
  PublishedSolutionTapQueue published_solution_tap_;
  CompassHeadingTapQueue compass_heading_tap_;
  FixedPositionPort configured_position_;
  std::optional<CanPositionInput> gps_;      // before geomagnetic_, which reads it
  std::optional<CanAirspeedInput> airspeed_;  // before ahrs_, which reads it
  bool can_airspeed_feeds_ahrs_ = false;
  NodeStatus status_;
  std::optional<SetResetSequencer> sequencer_;
  SensorAcquisition acquisition_;
  AttitudeHeading attitude_;
  GeomagneticMonitor geomagnetic_;
  AccelMonitor monitor_;
  Ahrs ahrs_;
  StatusCollector collector_;
  OutputPublisher publisher_;
  std::optional<ServiceHeartbeat> heartbeat_;
  CyclicExecutive executive_;
  std::optional<CanPublisher> can_publisher_;
  std::optional<LatencyProbe> latency_probe_;
  std::optional<CanNodeServices> node_services_;
  std::optional<CanCalibrationService> calibration_service_;  // last: its worker thread stops first
};

}  // namespace strapdown
