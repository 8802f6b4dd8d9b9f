// `strapdown run`'s CAN side: [--can IFACE | --can-log FILE] [--can-input FILE]
// [--profile canaerospace|canfix] [--node-id N]. With neither --can nor --can-log the node uses
// vcan0 when it exists and is up, else writes a candump log to paths.can_log_file.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "platform/linux/latency_probe.hpp"
#include "components/can_calibration_service/can_calibration_service.hpp"
#include "components/can_node_services/can_node_services.hpp"
#include "components/can_position_input/can_position_input.hpp"
#include "components/can_publisher/can_publisher.hpp"
#include "libraries/node_config/node_config.hpp"
#include "topology/node_topology/node_topology.hpp"
#include "platform/linux/candump_log_port.hpp"
#include "platform/linux/socketcan_port.hpp"

namespace strapdown::cli {

struct CanOptions {
  std::string interface;
  std::string log_file;
  std::string input_file;
  std::string profile;          // empty: can.profile from the config
  std::optional<int> node_id;   // empty: can.node_id from the config

  void add_to(CLI::App& app);
};

// What the node consumes from the bus besides service requests (null: not consumed).
struct CanNodeInputs {
  CanPositionInput* position = nullptr;            // GPS 1036-1038 and UTC 1200 (CANaerospace)
  CalibrationStore* calibration_store = nullptr;   // commit target of calibration over CAN
};

// The profile the options and the config select (nullopt: unknown name).
std::optional<can::Profile> selected_profile(const CanOptions& options, const NodeConfig& config);

// Built once at start-up, before the loop; lives as long as the node.
class CanNode {
 public:
  // Opens the port, adds the publisher as a sink (every frame) and the node services as a task;
  // with CANaerospace also the calibration services (and the GPS input when given).
  bool start(const CanOptions& options, const NodeConfig& config, NodeTopology& node, ClockPort& schedule,
             std::string& error, const CanNodeInputs& inputs = {});
  void report(std::FILE* out) const;
  const char* where() const { return where_.c_str(); }

 private:
  std::optional<SocketCanPort> socket_;
  std::optional<CandumpLogPort> log_;
  CanPort* port_ = nullptr;
  std::optional<CanPublisher> publisher_;
  std::optional<CanNodeServices> services_;
  std::unique_ptr<LatencyProbe> probe_;  // 40 kB of histogram: made once at start-up
  std::optional<CanCalibrationService> calibration_;
  CanPositionInput* position_ = nullptr;
  std::string where_;
};

}  // namespace strapdown::cli
