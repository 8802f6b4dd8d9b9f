#include "platform/linux/cli/can_options.hpp"

#include <cstring>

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

void CanOptions::apply(NodeConfig& config) const {
  if (!profile.empty()) config.can.profile = profile;
  if (node_id) config.can.node_id = *node_id;
}

bool CanNode::open(const CanOptions& o, const NodeConfig& config, std::span<const std::uint32_t> receive_ids,
                   std::string& error) {
  const std::optional<can::Profile> profile = can::profile_from_name(config.can.profile);
  if (!profile) {
    error = "unknown CAN profile";
    return false;
  }
  if (!o.interface.empty()) {
    socket_.emplace();
    if (!socket_->open(o.interface, receive_ids, false, error)) return false;
    port_ = &*socket_;
    where_ = "on " + o.interface;
  } else {
    // The demo: a virtual bus if there is one, else a log file candump/canplayer understand.
    if (o.log_file.empty() && SocketCanPort::check_interface("vcan0").empty()) {
      socket_.emplace();
      std::string ignored;
      if (socket_->open("vcan0", receive_ids, false, ignored)) {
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
  where_ = std::string(can::profile_name(*profile)) + " node " + std::to_string(config.can.node_id) + " " + where_;
  return true;
}

std::uint32_t CanNode::finish_log() {
  if (!log_) return 0;
  log_->flush();
  return log_->write_errors();
}

std::string CanNode::log_error() const {
  if (!log_ || log_->write_errors() == 0) return "";
  return std::strerror(log_->first_write_errno());
}

void CanNode::report(std::FILE* out, const NodeTopology& node) const {
  if (const LatencyProbe* probe = node.can_latency(); probe != nullptr && probe->count() > 0) {
    std::fprintf(out, "  latency sample -> CAN write(): median %.0f us, 99th percentile %.0f us (%llu publishes)\n",
                 probe->quantile_us(0.5), probe->quantile_us(0.99), static_cast<unsigned long long>(probe->count()));
  }
  if (node.can_publisher() == nullptr) return;
  const NodeCounters n = node.counters();
  const CanPortCounters& c = n.can_port;
  const CanPublisher::Counters& sent = n.can_publisher;
  const CanNodeServices::Counters& services = n.can_node_services;
  std::fprintf(out,
               "  CAN %s: %u frames sent, %u dropped (%u queue full, %u errors), %u received, %u error frames, "
               "%u bus-off, %u RX overflow drops, %u re-opens; IDS answered %u, TIS applied %u rejected %u, "
               "malformed %u\n",
               where_.c_str(), sent.sent_count, sent.dropped_count, c.tx_drop_full, c.tx_error, c.rx_frames,
               c.rx_error_frames, c.bus_off, c.rx_overflow_drops, c.reopen, services.ids_answered,
               services.tis_applied, services.tis_rejected, services.malformed);
  if (const CanCalibrationService* calibration = node.can_calibration(); calibration != nullptr) {
    std::fprintf(out, "  CAN calibration service: %u requests, %u refused, state %s\n", n.can_calibration.requests,
                 n.can_calibration.refused, cal_service::state_name(calibration->state()));
  }
  if (const CanPositionInput* position = node.can_position(); position != nullptr) {
    const CanPositionCounters& p = n.can_position;
    std::fprintf(out,
                 "  CAN GPS input: latitude %u, longitude %u, height %u, UTC %u frames; rejected %u (length %u, "
                 "type %u, not good %u, range %u); %s%s\n",
                 p.latitude, p.longitude, p.height, p.utc, position->rejected(), p.wrong_length, p.wrong_type,
                 p.not_good, p.out_of_range, position->has_gps() ? "GPS fix in use" : "no GPS fix",
                 position->stale() ? " (stale)" : "");
  }
  if (const CanAirspeedInput* airspeed = node.can_airspeed(); airspeed != nullptr) {
    const CanAirspeedCounters& a = n.can_airspeed;
    std::fprintf(out,
                 "  CAN airspeed input (TAS, %u): %u frames; rejected %u (length %u, type %u, index %u, not good %u, "
                 "range %u); meta %u; lost %u times; %s\n",
                 airspeed->id(), a.accepted, airspeed->rejected(), a.wrong_length, a.wrong_type, a.wrong_index,
                 a.not_good, a.out_of_range, a.meta, a.losses,
                 node.can_airspeed_feeds_ahrs() ? "feeds the AHRS" : "counted only (simulated or recorded sensors)");
  }
}

}  // namespace strapdown::cli
