#include "platform/linux/cli/can_options.hpp"

#include <array>
#include <vector>

namespace strapdown::cli {

void CanOptions::add_to(CLI::App& app) {
  CLI::Option* can = app.add_option("--can", interface, "SocketCAN interface to publish on (e.g. can0, vcan0)");
  CLI::Option* log = app.add_option("--can-log", log_file, "write the frames as a candump log file instead (- = stdout)");
  can->excludes(log);
  app.add_option("--can-input", input_file, "with --can-log: candump log of frames to receive (node service requests)")
      ->needs(log);
  app.add_option("--profile", profile, "CAN profile (default: can.profile)")->check(CLI::IsMember({"canaerospace", "canfix"}));
  app.add_option("--node-id", node_id, "CAN node ID (default: can.node_id)")->check(CLI::Range(1, 255));
}

std::optional<can::Profile> selected_profile(const CanOptions& o, const NodeConfig& config) {
  return can::profile_from_name(o.profile.empty() ? config.can.profile : o.profile);
}

bool CanNode::start(const CanOptions& o, const NodeConfig& config, NodeTopology& node, ClockPort& schedule,
                    std::string& error, const CanNodeInputs& inputs) {
  const std::optional<can::Profile> profile = selected_profile(o, config);
  if (!profile) {
    error = "unknown CAN profile";
    return false;
  }
  const auto node_id = static_cast<std::uint8_t>(o.node_id.value_or(config.can.node_id));
  // The IDs this node consumes, exactly: the node service requests of the profile (CANaerospace
  // channel 0; CAN-FIX every other node's node-specific channel), and with the GPS input
  // (CANaerospace) the position and UTC frames.
  const bool canaerospace = *profile == can::Profile::kCanaerospace;
  std::vector<std::uint32_t> consumed_ids;
  for (std::uint32_t id : CanNodeServices::requests_consumed(*profile)) consumed_ids.push_back(id);
  if (canaerospace && inputs.position != nullptr) {
    for (std::uint32_t id : {CanPositionInput::kLatitudeId, CanPositionInput::kLongitudeId,
                             CanPositionInput::kHeightId, CanPositionInput::kUtcId}) {
      consumed_ids.push_back(id);
    }
  }
  const std::span<const std::uint32_t> consumed = consumed_ids;

  if (!o.interface.empty()) {
    socket_.emplace();
    if (!socket_->open(o.interface, consumed, false, error)) return false;
    port_ = &*socket_;
    where_ = "on " + o.interface;
  } else {
    // The demo: a virtual bus if there is one, else a log file candump/canplayer understand.
    if (o.log_file.empty() && SocketCanPort::check_interface("vcan0").empty()) {
      socket_.emplace();
      std::string ignored;
      if (socket_->open("vcan0", consumed, false, ignored)) {
        port_ = &*socket_;
        where_ = "on vcan0";
      } else {
        socket_.reset();
      }
    }
    if (port_ == nullptr) {
      const std::string path = o.log_file.empty() ? config.paths.can_log_file : o.log_file;
      log_.emplace();
      if (!log_->open_output(path, "vcan0", error)) return false;
      if (!o.input_file.empty() && !log_->open_input(o.input_file, error)) return false;
      port_ = &*log_;
      where_ = "to candump log " + path;
    }
  }
  publisher_.emplace(*profile, node_id, *port_, schedule, node.executive().period_ns());
  services_.emplace(*port_, *publisher_);
  // The publisher behind a latency probe: sample time stamp to its frames leaving write().
  probe_ = std::make_unique<LatencyProbe>(*publisher_, schedule);
  if (!node.add_sink(*probe_, 1) ||
      !node.executive().add_task("can_node_services", *services_, config.budget.output_us)) {
    error = "no room for the CAN publisher in the topology";
    return false;
  }
  if (canaerospace) {
    if (inputs.position != nullptr && !services_->add_consumer(*inputs.position)) {
      error = "no room for the GPS input";
      return false;
    }
    position_ = inputs.position;
    CalibrationServiceInputs cal;
    cal.solution = &node.latest();
    cal.sample = &node.latest_sample();
    cal.geomagnetic = &node.geomagnetic_monitor();
    cal.store = inputs.calibration_store;
    calibration_.emplace(config, node_id, cal);  // starts its worker thread now
    // Offering one sample is one pass over at most 600 held ones: a few microseconds natively.
    constexpr double kCalibrationCollectBudget_us = 500.0;
    if (!services_->add_extension(*calibration_) ||
        !node.executive().add_task("can_calibration", *calibration_, kCalibrationCollectBudget_us)) {
      error = "no room for the calibration service in the topology";
      return false;
    }
  }
  where_ = std::string(can::profile_name(*profile)) + " node " + std::to_string(node_id) + " " + where_;
  return true;
}

void CanNode::report(std::FILE* out) const {
  if (probe_ && probe_->count() > 0) {
    std::fprintf(out, "  latency sample -> CAN write(): median %.0f us, 99th percentile %.0f us (%llu publishes)\n",
                 probe_->quantile_us(0.5), probe_->quantile_us(0.99), static_cast<unsigned long long>(probe_->count()));
  }
  if (!publisher_ || port_ == nullptr) return;
  const CanPortCounters c = port_->counters();
  std::fprintf(out,
               "  CAN %s: %u frames sent, %u dropped (%u queue full, %u errors), %u received, %u error frames, "
               "%u bus-off, %u RX overflow drops, %u re-opens; IDS answered %u, TIS applied %u rejected %u, "
               "malformed %u\n",
               where_.c_str(), publisher_->sent_count(), publisher_->dropped_count(), c.tx_drop_full, c.tx_error,
               c.rx_frames, c.rx_error_frames, c.bus_off, c.rx_overflow_drops, c.reopen, services_->ids_answered(),
               services_->tis_applied(), services_->tis_rejected(), services_->malformed());
  if (calibration_) {
    std::fprintf(out, "  CAN calibration service: %u requests, %u refused, state %s\n", calibration_->requests(),
                 calibration_->refused(), cal_service::state_name(calibration_->state()));
  }
  if (position_ != nullptr) {
    const CanPositionCounters& p = position_->counters();
    std::fprintf(out,
                 "  CAN GPS input: latitude %u, longitude %u, height %u, UTC %u frames; rejected %u (length %u, "
                 "type %u, not good %u, range %u); %s%s\n",
                 p.latitude, p.longitude, p.height, p.utc, position_->rejected(), p.wrong_length, p.wrong_type,
                 p.not_good, p.out_of_range, position_->has_gps() ? "GPS fix in use" : "no GPS fix",
                 position_->stale() ? " (stale)" : "");
  }
}

}  // namespace strapdown::cli
