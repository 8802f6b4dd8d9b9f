#include "topology/node_topology/node_topology.hpp"

namespace strapdown {
namespace {
PositionFix fix_from_config(const PositionConfig& p) {
  PositionFix fix;
  fix.valid = p.source == PositionSource::kConfig;
  fix.lat_deg = p.lat_deg;
  fix.lon_deg = p.lon_deg;
  fix.alt_m = p.alt_m;
  fix.decimal_year = p.decimal_year;
  return fix;
}
}  // namespace

NodeTopology::NodeTopology(const NodeConfig& config, const TopologyPorts& ports)
    : config_(config),
      configured_position_(fix_from_config(config_.position)),
      acquisition_(config_, ports.sensor != nullptr ? &measurement_queue_ : nullptr,
                   ports.sensor != nullptr ? nullptr : ports.recording, sample_queue_),
      attitude_(config_, ports.calibration_store != nullptr ? *ports.calibration_store
                         : ports.calibration != nullptr ? *ports.calibration : identity_calibration_,
                sample_queue_, attitude_queue_),
      geomagnetic_(config_, ports.geomagnetic_model, ports.position != nullptr ? ports.position : &configured_position_,
                   attitude_queue_, geomagnetic_queue_),
      monitor_(config_, geomagnetic_queue_, monitor_queue_),
      collector_(*this),
      publisher_(monitor_queue_, status_),
      executive_(*ports.schedule, *ports.timer, config_.frame.rate_Hz) {
  const BudgetConfig& b = config_.budget;
  // A flag test and an index flip: no configurable budget needed.
  constexpr double kCalibrationSwapBudget_us = 20.0;
  if (ports.calibration_store != nullptr) {
    executive_.add_task("calibration_store", *ports.calibration_store, kCalibrationSwapBudget_us);
  }
  if (ports.sensor != nullptr) {
    sequencer_.emplace(config_, *ports.sensor, *ports.schedule, measurement_queue_);
    executive_.add_task("set_reset_sequencer", *sequencer_, b.set_reset_sequencer_us);
  }
  executive_.add_task("sensor_acquisition", acquisition_, b.sensor_acquisition_us);
  executive_.add_task("attitude_heading", attitude_, b.attitude_heading_us);
  executive_.add_task("geomagnetic_monitor", geomagnetic_, b.geomagnetic_monitor_us);
  executive_.add_task("accel_monitor", monitor_, b.accel_monitor_us);
  executive_.add_task("status", collector_, b.accel_monitor_us);
  executive_.add_task("output_publisher", publisher_, b.output_us);
}

void NodeTopology::StatusCollector::run(const FrameContext& /*frame*/) {
  NodeTopology& n = node_;
  NodeStatus& s = n.status_;
  const CyclicExecutive& e = n.executive_;
  s.overrun = e.overrun_count() != s.overrun_count;
  s.overrun_count = e.overrun_count();
  s.frame_late_count = e.frame_late_count();
  s.clock_jump_count = e.clock_jump_count();
  const std::uint32_t overflows = n.measurement_queue_.overflow_count() + n.sample_queue_.overflow_count() +
                                  n.attitude_queue_.overflow_count() + n.geomagnetic_queue_.overflow_count() +
                                  n.monitor_queue_.overflow_count();
  s.queue_overflow = overflows != s.queue_overflow_count;
  s.queue_overflow_count = overflows;
  s.missed_sample_count = n.acquisition_.missed_sample_count();
  if (n.sequencer_) {
    const Eigen::Vector3d offset_mG = n.sequencer_->tracked_offset_mG();
    for (int i = 0; i < 3; ++i) s.set_reset_offset_mG[i] = offset_mG[i];
  }
  s.flags = n.publisher_.latest().flags;
}

}  // namespace strapdown
