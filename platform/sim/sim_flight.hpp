// A simulated flight through the node's real topology, in-process: the simulated sensor head,
// set/reset, acquisition, attitude_heading, the monitors, the AHRS and the output publisher, one
// frame at a time on a simulated clock. Each published solution comes with the truth at its time.
// Used by the AHRS flight tests and the figure tool (link node_topology and strapdown_sim).
#pragma once

#include <cmath>

#include "topology/node_topology/node_topology.hpp"
#include "interfaces/frames.hpp"
#include "platform/sim/sim_clock.hpp"
#include "platform/sim/sim_sensor_port.hpp"
#include "platform/sim/trajectory.hpp"

namespace strapdown::sim {

struct FlightSample {
  AttitudeSolution solution;
  VehicleState truth;          // at the solution's time
  double truth_heading_mag_deg;  // the body's magnetic heading
};

// Calls on_sample(const FlightSample&) for every frame. `configure(SimSensorPort&, double t_s)`
// runs before each frame (faults, disturbances). With a geomagnetic model (and [position] in the
// config) the node checks the field against it (mag_disturbance, blackout).
template <typename OnSample, typename Configure>
void fly(const NodeConfig& config, const ProfileOptions& profile, double duration_s, OnSample&& on_sample,
         Configure&& configure, const GeomagneticModel* model = nullptr,
         const CalibrationSource* calibration = nullptr) {
  const Trajectory trajectory(profile);
  SimClock clock;
  SimClock timer;
  SimSensorPort sensor(config, trajectory, clock);
  TopologyPorts ports;
  ports.sensor = &sensor;
  ports.schedule = &clock;
  ports.timer = &timer;
  ports.geomagnetic_model = model;
  ports.calibration = calibration;  // null: identity, reported as uncalibrated
  NodeTopology node(config, ports);
  struct Sink final : SolutionSinkPort {
    void publish(const AttitudeSolution& s, const NodeStatus&) override {
      latest = s;
      fresh = true;
    }
    AttitudeSolution latest;
    bool fresh = false;
  } sink;
  node.add_sink(sink, 1);
  const Eigen::Vector3d field = sensor.field_ned_G();
  const double declination_deg = rad_to_deg(std::atan2(field.y(), field.x()));
  const auto frames = static_cast<std::uint64_t>(std::llround(duration_s * config.frame.rate_Hz));
  for (std::uint64_t i = 0; i < frames; ++i) {
    const TimeNs t_ns = static_cast<TimeNs>(std::llround(static_cast<double>(i) * 1e9 / config.frame.rate_Hz));
    clock.set_ns(t_ns);
    configure(sensor, to_seconds(t_ns));
    node.executive().run_frame(t_ns);
    if (!sink.fresh) continue;
    sink.fresh = false;
    FlightSample f{sink.latest, trajectory.at(to_seconds(sink.latest.time_ns)), 0.0};
    f.truth_heading_mag_deg = wrap_360(f.truth.heading_deg - declination_deg);
    on_sample(f);
  }
}

template <typename OnSample>
void fly(const NodeConfig& config, const ProfileOptions& profile, double duration_s, OnSample&& on_sample) {
  fly(config, profile, duration_s, on_sample, [](SimSensorPort&, double) {});
}

}  // namespace strapdown::sim
