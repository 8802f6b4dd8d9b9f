#include "topology/node_topology/node_topology.hpp"

#include <algorithm>
#include <array>
#include <cassert>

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

// parse_config accepts only the profile names can_codec knows, so nullopt means "no CAN port".
std::optional<can::Profile> can_profile_of(const NodeConfig& config, const TopologyPorts& ports) {
  if (ports.can.port == nullptr) return std::nullopt;
  return can::profile_from_name(config.can.profile);
}

// GPS from the bus (CANaerospace): the configured position until the first fix.
std::optional<CanPositionInput> make_gps(bool wanted, const NodeConfig& config, ClockPort& schedule) {
  if (!wanted) return std::nullopt;
  return std::optional<CanPositionInput>(std::in_place, fix_from_config(config.position), config.position.decimal_year,
                                         schedule);
}
}  // namespace

std::span<const std::uint32_t> NodeTopology::can_receive_ids(const NodeConfig& config, const CanTopologyPorts& can) {
  static constexpr std::array<std::uint32_t, 2> kServicesOnly{can::kServiceRequestId, CanAirspeedInput::kCanaerospaceId};
  static constexpr std::array<std::uint32_t, 6> kWithGps{can::kServiceRequestId,      CanAirspeedInput::kCanaerospaceId,
                                                         CanPositionInput::kLatitudeId, CanPositionInput::kLongitudeId,
                                                         CanPositionInput::kHeightId,   CanPositionInput::kUtcId};
  // CAN-FIX: the true airspeed and the node-specific requests of every other node (1761-2015);
  // no GPS input there.
  static const std::array<std::uint32_t, 1 + CanNodeServices::kCanfixRequestIdCount> kCanfix = [] {
    std::array<std::uint32_t, 1 + CanNodeServices::kCanfixRequestIdCount> ids{};
    ids[0] = CanAirspeedInput::kCanfixId;
    const std::span<const std::uint32_t> requests = CanNodeServices::requests_consumed(can::Profile::kCanfix);
    assert(requests.size() == CanNodeServices::kCanfixRequestIdCount);
    std::copy(requests.begin(), requests.end(), ids.begin() + 1);
    return ids;
  }();
  if (can::profile_from_name(config.can.profile) == can::Profile::kCanfix) return kCanfix;
  if (can::profile_from_name(config.can.profile) != can::Profile::kCanaerospace) return {};
  return can.gps_position ? std::span<const std::uint32_t>(kWithGps) : std::span<const std::uint32_t>(kServicesOnly);
}

NodeTopology::NodeTopology(const NodeConfig& config, const TopologyPorts& ports)
    : calibration_store_(ports.calibration_store),
      can_port_(ports.can.port),
      can_profile_(can_profile_of(config, ports)),
      calibration_over_can_(can_profile_ == can::Profile::kCanaerospace),
      configured_position_(fix_from_config(config.position)),
      gps_(make_gps(calibration_over_can_ && ports.can.gps_position, config, *ports.schedule)),
      airspeed_(can_profile_ && ports.airspeed == nullptr
                    ? std::optional<CanAirspeedInput>(std::in_place, *ports.schedule, *can_profile_)
                    : std::nullopt),
      acquisition_(config.mag, config.acc, config.temp, config.attitude, ports.sensor != nullptr ? &measurement_queue_ : nullptr,
                   ports.sensor != nullptr ? nullptr : ports.recording, sample_queue_,
                   calibration_over_can_ ? &raw_sample_tap_ : nullptr, config.gyro),
      attitude_(config.attitude, ports.calibration_store != nullptr ? *ports.calibration_store
                         : ports.calibration != nullptr ? *ports.calibration : identity_calibration_,
                sample_queue_, attitude_queue_, calibration_over_can_ ? &compass_heading_tap_ : nullptr),
      geomagnetic_(config.geomagnetic, config.monitor, config.attitude, ports.geomagnetic_model,
                   gps_ ? &*gps_ : ports.position != nullptr ? ports.position : &configured_position_,
                   attitude_queue_, geomagnetic_queue_),
      monitor_(config.monitor, config.attitude, geomagnetic_queue_, monitor_queue_),
      ahrs_(config.ahrs, config.attitude, config.monitor, monitor_queue_, ahrs_queue_,
            ports.calibration_store != nullptr ? static_cast<const CalibrationSource*>(ports.calibration_store)
            : ports.calibration != nullptr ? ports.calibration : &identity_calibration_,
            ports.airspeed != nullptr                 ? ports.airspeed
            : airspeed_ && ports.can.airspeed_to_ahrs ? &*airspeed_
                                                      : nullptr),
      collector_(*this),
      publisher_(ahrs_queue_, status_, calibration_over_can_ ? &published_solution_tap_ : nullptr),
      executive_(*ports.schedule, *ports.timer, config.frame.rate_Hz) {
  can_airspeed_feeds_ahrs_ = airspeed_ && ports.can.airspeed_to_ahrs;
  executive_.set_timing_every(ports.budget_timing_every);
  const BudgetConfig& b = config.budget;
  if (ports.calibration_store != nullptr) {
    executive_.add_task("calibration_store", *ports.calibration_store, b.calibration_store_us);
  }
  if (ports.sensor != nullptr) {
    sequencer_.emplace(config.set_reset, config.mag, *ports.sensor, *ports.schedule, measurement_queue_);
    executive_.add_task("set_reset_sequencer", *sequencer_, b.set_reset_sequencer_us);
  }
  executive_.add_task("sensor_acquisition", acquisition_, b.sensor_acquisition_us);
  executive_.add_task("attitude_heading", attitude_, b.attitude_heading_us);
  executive_.add_task("geomagnetic_monitor", geomagnetic_, b.geomagnetic_monitor_us);
  executive_.add_task("accel_monitor", monitor_, b.accel_monitor_us);
  executive_.add_task("ahrs", ahrs_, b.ahrs_us);
  executive_.add_task("status", collector_, b.status_us);
  executive_.add_task("output_publisher", publisher_, b.output_us);
  if (ports.service != nullptr) {
    heartbeat_.emplace(*ports.service);
    executive_.add_task("service_heartbeat", *heartbeat_, b.service_heartbeat_us);
  }
  if (!can_profile_) return;

  // The CAN side: the publisher as a sink of output_publisher (behind the latency probe when
  // asked), the node services as a task; with CANaerospace also the GPS input and the
  // calibration service (its worker thread starts now, at start-up).
  const int divisor = std::max(1, ports.can.output_divisor);
  const auto node_id = static_cast<std::uint8_t>(config.can.node_id);
  can_publisher_.emplace(*can_profile_, node_id, *ports.can.port, *ports.schedule, executive_.period_ns() * divisor,
                         config.gyro.present);
  SolutionSinkPort* can_sink = &*can_publisher_;
  if (ports.can.measure_latency) can_sink = &latency_probe_.emplace(*can_publisher_, *ports.schedule);
  publisher_.add_sink(*can_sink, divisor);
  node_services_.emplace(*ports.can.port, *can_publisher_);
  executive_.add_task("can_node_services", *node_services_, b.can_node_services_us);
  if (airspeed_) node_services_->add_consumer(*airspeed_);
  if (!calibration_over_can_) return;
  if (gps_) node_services_->add_consumer(*gps_);
  calibration_service_.emplace(config.monitor, config.attitude, node_id, published_solution_tap_, raw_sample_tap_,
                               compass_heading_tap_, ports.calibration_store);
  node_services_->add_extension(*calibration_service_);
  executive_.add_task("can_calibration", *calibration_service_, b.can_calibration_us);
}

NodeCounters NodeTopology::counters() const {
  NodeCounters c;
  c.overrun_count = executive_.overrun_count();
  c.frame_late_count = executive_.frame_late_count();
  c.clock_jump_count = executive_.clock_jump_count();
  c.outage_count = executive_.outage_count();
  c.longest_outage_ns = executive_.longest_outage_ns();
  c.queue_overflow_count = measurement_queue_.overflow_count() + sample_queue_.overflow_count() +
                           attitude_queue_.overflow_count() + geomagnetic_queue_.overflow_count() +
                           monitor_queue_.overflow_count() + ahrs_queue_.overflow_count() + raw_sample_tap_.overflow_count() +
                           published_solution_tap_.overflow_count() + compass_heading_tap_.overflow_count();
  if (sequencer_) c.sequencer = sequencer_->counters();
  c.acquisition = acquisition_.counters();
  c.attitude = attitude_.counters();
  c.monitor = monitor_.counters();
  c.output = publisher_.counters();
  c.geomagnetic = geomagnetic_.counters();
  c.ahrs = ahrs_.counters();
  if (calibration_store_ != nullptr) c.calibration_store = calibration_store_->counters();
  if (can_port_ != nullptr) c.can_port = can_port_->counters();
  if (can_publisher_) c.can_publisher = can_publisher_->counters();
  if (node_services_) c.can_node_services = node_services_->counters();
  if (gps_) c.can_position = gps_->counters();
  if (airspeed_) c.can_airspeed = airspeed_->counters();
  if (calibration_service_) c.can_calibration = calibration_service_->counters();
  if (heartbeat_) c.heartbeat = heartbeat_->counters();
  return c;
}

void NodeTopology::StatusCollector::run(const FrameContext& /*frame*/) {
  NodeTopology& n = node_;
  NodeStatus& s = n.status_;
  const NodeCounters c = n.counters();
  s.overrun = c.overrun_count != s.overrun_count;
  s.overrun_count = c.overrun_count;
  s.frame_late_count = c.frame_late_count;
  s.clock_jump_count = c.clock_jump_count;
  s.outage_count = c.outage_count;
  s.longest_outage_ns = c.longest_outage_ns;
  s.queue_overflow = c.queue_overflow_count != s.queue_overflow_count;
  s.queue_overflow_count = c.queue_overflow_count;
  s.missed_sample_count = c.acquisition.missed_sample_count;
  s.can_tx_drop_count = c.can_port.tx_drop_full + c.can_port.tx_error;
  s.can_rx_error_count = c.can_port.rx_error_frames + c.can_port.rx_overflow_drops + c.can_publisher.rx_malformed_count;
  s.can_bus_off_count = c.can_port.bus_off;
  if (n.sequencer_) {
    const Eigen::Vector3d offset_mG = n.sequencer_->tracked_offset_mG();
    for (int i = 0; i < 3; ++i) s.set_reset_offset_mG[i] = offset_mG[i];
  }
  // s.flags: output_publisher's, stamped from the solution it sends this frame.
}

}  // namespace strapdown
