// A small DBC reader: the subset our DBC files and most others use (BO_, SG_ with simple
// multiplexing, SIG_VALTYPE_, VAL_, BA_ "GenMsgCycleTime"). `strapdown monitor` decodes by it,
// so the monitor shows what the given DBC says, not what the node's tables say; a test checks
// that reading dbc/*.dbc gives the node's tables back.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "libraries/can_codec/can_codec.hpp"
#include "interfaces/can_port.hpp"

namespace strapdown {

struct DbcSignal {
  std::string name;
  std::string unit;
  can::SignalLayout layout;
  int mux = can::kNotMultiplexed;
  std::map<std::int64_t, std::string> values;  // VAL_ descriptions
};

struct DbcMessage {
  std::uint32_t id = 0;  // with kCanExtendedFlag for 29-bit IDs (DBC bit 31)
  std::string name;
  std::uint8_t dlc = 0;
  std::uint32_t cycle_ms = 0;
  std::vector<DbcSignal> signals;
  const DbcSignal* find(const std::string& signal_name) const;
};

struct DbcFile {
  std::vector<DbcMessage> messages;
  const DbcMessage* find(std::uint32_t id) const;
};

struct DecodedValue {
  const DbcSignal* signal = nullptr;
  double value = 0.0;
};

// Parse errors name the line.
std::optional<DbcFile> parse_dbc(const std::string& text, std::string& error);
std::optional<DbcFile> read_dbc_file(const std::string& path, std::string& error);
// The signals present in this frame (multiplexed ones only under their multiplexor value; a
// signal that does not fit in the frame's DLC is left out).
std::vector<DecodedValue> decode_frame(const DbcMessage& message, const CanFrame& frame);

}  // namespace strapdown
