// dbc_reader: the one DBC reader in the tree, for the subset our DBC files and most others use
// (BO_, SG_ with simple multiplexing, SIG_VALTYPE_, VAL_, CM_, BA_ "GenMsgCycleTime").
// Two users: tools/dbc_codegen turns dbc/*.dbc into the codec's tables at build time, and
// `strapdown monitor` decodes a bus by whatever DBC it is given at run time.
#pragma once

#include <cstddef>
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
  std::string comment;                         // CM_ SG_
};

struct DbcMessage {
  std::uint32_t id = 0;  // with kCanExtendedFlag for 29-bit IDs (DBC bit 31)
  std::string name;
  std::uint8_t dlc = 0;
  std::uint32_t cycle_ms = 0;
  std::string transmitter;  // the BO_ line's node ("Vector__XXX": none named)
  std::string comment;      // CM_ BO_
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

// Parse errors name the line. A text with no message (no BO_ line) is not a DBC: an error.
std::optional<DbcFile> parse_dbc(const std::string& text, std::string& error);
// Ours are 10-24 kB and a vehicle's whole bus a few MB; past this a file is refused unread
// (/dev/urandom, a log given by mistake), as is a folder.
inline constexpr std::size_t kMaxDbcBytes = 16u << 20;
std::optional<DbcFile> read_dbc_file(const std::string& path, std::string& error);
// The signals present in this frame (multiplexed ones only under their multiplexor value; a
// signal that does not fit in the frame's DLC is left out).
std::vector<DecodedValue> decode_frame(const DbcMessage& message, const CanFrame& frame);

}  // namespace strapdown
