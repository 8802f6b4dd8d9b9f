// can_frames: the node's two CAN profiles, as dbc/strapdown-canaerospace.dbc (CANaerospace V1.7,
// the default) and dbc/strapdown-canfix.dbc (MakerPlane CAN-FIX) define them.
//
// The tables are generated at build time by tools/dbc_codegen into the build tree
// (generated/dbc/strapdown_canaerospace.hpp, generated/dbc/strapdown_canfix.hpp): one struct per
// message with its ID, DLC, cycle time and one SignalSpec constant per signal. Code that fills or
// reads a frame names the message and signal it means, e.g.
//   cas::BodyPitchAngle::kFrameId, cas::BodyPitchAngle::kBodyPitchAngle (the value signal),
// so a change in the DBC (ID, factor, offset, length) changes the node when it is rebuilt.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "libraries/can_codec/can_codec.hpp"
#include "dbc/strapdown_canaerospace.hpp"
#include "dbc/strapdown_canfix.hpp"

namespace strapdown::can {

namespace cas = dbc::canaerospace;
namespace fix = dbc::canfix;

enum class Profile : std::uint8_t { kCanaerospace, kCanfix };

std::span<const MessageSpec> profile_messages(Profile profile);
const MessageSpec* find_message(Profile profile, std::uint32_t id);
std::optional<Profile> profile_from_name(std::string_view name);
std::string_view profile_name(Profile profile);
// The periodic messages of a profile at their GenMsgCycleTime.
BusLoad profile_bus_load(Profile profile);

// CAN-FIX node-specific messages sit at 1760 + node ID (the spec's formula); the DBC holds
// node 1's.
inline constexpr std::uint32_t kCanfixNodeSpecificBase = 1760;
// CANaerospace node service channel 0: request and response IDs as the DBC has them.
inline constexpr std::uint32_t kServiceRequestId = cas::NodeServiceRequest::kFrameId;
inline constexpr std::uint32_t kServiceResponseId = cas::NodeServiceResponse::kFrameId;

// CANaerospace data types (byte 1), as the DBC's DataType value table names them.
namespace data_type {
using Values = cas::NodeServiceResponse::DataTypeValues;
inline constexpr std::uint8_t kNoData = Values::kNodata, kError = Values::kError, kFloat = Values::kFloat,
                              kLong = Values::kLong, kUlong = Values::kUlong, kShort = Values::kShort,
                              kUshort = Values::kUshort, kChar = Values::kChar, kUchar = Values::kUchar,
                              kShort2 = Values::kShort2, kUshort2 = Values::kUshort2, kChar4 = Values::kChar4, kUchar4 = Values::kUchar4,
                              kDoubleH = Values::kDoubleh, kDoubleL = Values::kDoublel;
}  // namespace data_type

}  // namespace strapdown::can
