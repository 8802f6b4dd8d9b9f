// Test support: the node on the simulated sensor head, built through the production topology
// (topology/node_topology) -- the one helper the allocation, soak and fault-injection tests use,
// so they test the wiring the node runs, CAN side included, not a copy of it.
//
//   strapdown::testing::SimulatedNodeOptions o;
//   o.flight.kind = sim::ProfileKind::kTurn;
//   o.can.port = &my_can_port;            // optional: the CAN side, as `strapdown run` wires it
//   strapdown::testing::SimulatedNode n(config, o);
//   n.node.executive().run_realtime(100);
#pragma once

#include "platform/linux/monotonic_clock.hpp"
#include "platform/sim/sim_clock.hpp"
#include "platform/sim/sim_sensor_port.hpp"
#include "platform/sim/trajectory.hpp"
#include "topology/node_topology/node_topology.hpp"

namespace strapdown::testing {

struct SimulatedNodeOptions {
  sim::ProfileOptions flight{};
  // true: budgets timed on CLOCK_MONOTONIC, as on the node; false: on a simulated clock that only
  // moves when the test moves it (no overrun unless a test makes one).
  bool wall_clock_timer = true;
  CanTopologyPorts can{};                      // can.port null: no CAN side
  // The schedule clock (the simulated flight's time); null: the node's own. A test passes one
  // when a port made before the node must share it (a CAN port that time-stamps frames).
  SimClock* schedule = nullptr;
  const GeomagneticModel* geomagnetic_model = nullptr;
  PositionPort* position = nullptr;            // null: the configured [position]
  CalibrationStore* calibration_store = nullptr;
  const CalibrationSource* calibration = nullptr;  // a fixed table (calibration_store wins)
};

class SimulatedNode {
 public:
  explicit SimulatedNode(const NodeConfig& node_config, const SimulatedNodeOptions& options = {})
      : config(node_config),
        trajectory(options.flight),
        clock(options.schedule != nullptr ? *options.schedule : own_clock_),
        sensor(config, trajectory, clock),
        node(config, ports(options)) {}
  SimulatedNode(const SimulatedNode&) = delete;
  SimulatedNode& operator=(const SimulatedNode&) = delete;

  void run(std::uint64_t frames) { node.executive().run_realtime(frames); }

  NodeConfig config;
  sim::Trajectory trajectory;

 private:
  SimClock own_clock_;

 public:
  SimClock& clock;        // the schedule clock: the simulated flight's time
  SimClock sim_timer;
  MonotonicClock wall_timer;
  sim::SimSensorPort sensor;
  NodeTopology node;

 private:
  TopologyPorts ports(const SimulatedNodeOptions& o) {
    TopologyPorts p;
    p.sensor = &sensor;
    p.schedule = &clock;
    p.timer = o.wall_clock_timer ? static_cast<ClockPort*>(&wall_timer) : &sim_timer;
    p.geomagnetic_model = o.geomagnetic_model;
    p.position = o.position;
    p.calibration_store = o.calibration_store;
    p.calibration = o.calibration;
    p.can = o.can;
    return p;
  }
};

}  // namespace strapdown::testing
