// `strapdown run`'s CAN side: [--can IFACE | --can-log FILE] [--can-input FILE]
// [--profile canaerospace|canfix] [--node-id N]. With neither --can nor --can-log the node uses
// vcan0 when it exists and is up, else writes a candump log to paths.can_log_file.
// The command line only chooses and opens the port and prints; the topology wires every CAN task.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <span>
#include <string>

#include "libraries/node_config/node_config.hpp"
#include "platform/linux/candump_log_port.hpp"
#include "platform/linux/socketcan_port.hpp"
#include "topology/node_topology/node_topology.hpp"

namespace strapdown::cli {

struct CanOptions {
  std::string interface;
  std::string log_file;
  std::string input_file;
  std::string profile;          // empty: can.profile from the config
  std::optional<int> node_id;   // empty: can.node_id from the config

  void add_to(CLI::App& app);
  // Writes --profile and --node-id into the config's [can] section (the topology reads it there).
  void apply(NodeConfig& config) const;
};

// The port the options choose, opened once at start-up; lives as long as the node.
class CanNode {
 public:
  // receive_ids: what the node consumes (NodeTopology::can_receive_ids), the socket's filter.
  bool open(const CanOptions& options, const NodeConfig& config, std::span<const std::uint32_t> receive_ids,
            std::string& error);
  CanPort* port() { return port_; }
  // The run summary's CAN lines, from the node's own counters.
  void report(std::FILE* out, const NodeTopology& node) const;
  const char* where() const { return where_.c_str(); }
  // After the loop: flushes a candump log and returns how many of its lines were not written
  // (0 on a socket). Each lost line is also in the summary's "errors".
  std::uint32_t finish_log();
  // The first reason a log line was not written (strerror), or "" when none was lost.
  std::string log_error() const;

 private:
  std::optional<SocketCanPort> socket_;
  std::optional<CandumpLogPort> log_;
  CanPort* port_ = nullptr;
  std::string where_;
};

}  // namespace strapdown::cli
