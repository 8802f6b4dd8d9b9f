// can_codec: the DBC files in dbc/ as C++ tables, and one generic pack/unpack driven by them.
//
// The tables below are a hand copy of dbc/strapdown-canaerospace.dbc and dbc/strapdown-canfix.dbc
// (the DBC files are the source). Two tests keep them equal: tests/can_dbc compares a dump of
// these tables with the DBC as python3-canmatrix parses it (and has canmatrix decode frames we
// encode), and tests/can_codec compares them with our own DBC reader. Scale and offset live in
// one place (SignalLayout); encoding rounds to nearest and clamps to the signal's range.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace strapdown::can {

enum class ByteOrder : std::uint8_t { kLittleEndian, kBigEndian };  // DBC @1 (Intel) / @0 (Motorola)
enum class ValueType : std::uint8_t { kUnsigned, kSigned, kFloat32 };  // + / - / SIG_VALTYPE_ 1

// Bit layout and scaling of one signal, exactly as a DBC SG_ line states it.
struct SignalLayout {
  std::uint16_t start_bit = 0;   // DBC convention: the LSB for @1, the MSB (sawtooth numbering) for @0
  std::uint8_t length_bits = 8;
  ByteOrder order = ByteOrder::kLittleEndian;
  ValueType type = ValueType::kUnsigned;
  double factor = 1.0;
  double offset = 0.0;
  double min = 0.0;              // physical range; min == max means "no range" (DBC [0|0])
  double max = 0.0;
};

inline constexpr int kNotMultiplexed = -1;
inline constexpr int kMultiplexor = -2;

struct SignalSpec {
  std::string_view name;
  SignalLayout layout;
  std::string_view unit;
  int mux = kNotMultiplexed;     // >= 0: present only when the multiplexor signal has this value
};

// What a message of our own profile carries (how the publisher fills it).
enum class Quantity : std::uint8_t {
  kAccLongitudinal_g, kAccLateral_g, kAccNormal_g,
  kPitch_deg, kRoll_deg,
  kHeading180_deg, kHeadingRate_deg_s, kHeadingMag_deg, kDeclination_deg, kHeadingTrue180_deg,
  kStatusFlags, kStatusCounters,
  kServiceRequest, kServiceResponse,  // node services: not published periodically
};

struct MessageSpec {
  std::uint32_t id = 0;
  std::string_view name;
  std::uint8_t dlc = 8;
  std::uint32_t cycle_ms = 0;    // BA_ "GenMsgCycleTime"; 0 = event-driven
  std::span<const SignalSpec> signals;
  Quantity quantity = Quantity::kServiceRequest;

  const SignalSpec* find(std::string_view signal_name) const;
};

enum class Profile : std::uint8_t { kCanaerospace, kCanfix };

std::span<const MessageSpec> profile_messages(Profile profile);
const MessageSpec* find_message(Profile profile, std::uint32_t id);
std::optional<Profile> profile_from_name(std::string_view name);
std::string_view profile_name(Profile profile);

// CAN-FIX node-specific messages sit at 1760 + node ID; the tables hold node 1's.
inline constexpr std::uint32_t kCanfixNodeSpecificBase = 1760;
// CANaerospace node service channel 0.
inline constexpr std::uint32_t kServiceRequestId = 128;
inline constexpr std::uint32_t kServiceResponseId = 129;

// CANaerospace data types (byte 1).
namespace data_type {
inline constexpr std::uint8_t kNoData = 0, kError = 1, kFloat = 2, kLong = 3, kUlong = 4, kShort = 6,
                              kUshort = 7, kChar = 9, kUchar = 10, kShort2 = 12, kUchar4 = 16;
}

// ---- generic pack / unpack -------------------------------------------------------------------
// True when every bit of the signal lies inside `dlc` bytes.
bool signal_fits(const SignalLayout& s, std::uint8_t dlc);
// Raw bits of the signal (unsigned, right-aligned). The caller has checked signal_fits.
std::uint64_t extract_raw(const SignalLayout& s, const std::uint8_t* data);
void insert_raw(const SignalLayout& s, std::uint64_t raw, std::uint8_t* data);
// Physical -> raw: clamp to [min, max], then (value - offset) / factor rounded half away from zero
// (52.8 / 0.025 -> 2112, never 2111), then clamp to what the raw type can hold. Float32 signals
// carry the IEEE-754 bits of the (clamped) value. NaN encodes as raw 0 (integer signals) or NaN.
std::uint64_t physical_to_raw(const SignalLayout& s, double value);
// Raw -> physical: sign-extended for signed signals, bit-cast for float32.
double raw_to_physical(const SignalLayout& s, std::uint64_t raw);
// Both steps at once, with the length check. False (frame untouched / nothing decoded) when the
// signal does not fit in dlc bytes.
bool encode_signal(const SignalLayout& s, double value, std::uint8_t* data, std::uint8_t dlc);
std::optional<double> decode_signal(const SignalLayout& s, const std::uint8_t* data, std::uint8_t dlc);

// ---- bus load ------------------------------------------------------------------------------
// Bits on the wire for a classic CAN frame with an 11-bit ID: 47 + 8*dlc nominal (111 for 8
// bytes), plus at most one stuff bit per 4 bits of the 34 + 8*dlc stuffable bits (135 for 8).
int frame_bits_nominal(std::uint8_t dlc);
int frame_bits_worst(std::uint8_t dlc);

struct BusLoad {
  double frames_per_s = 0.0;
  double bits_per_s_nominal = 0.0;
  double bits_per_s_worst = 0.0;
  double percent_nominal(double bitrate) const { return 100.0 * bits_per_s_nominal / bitrate; }
  double percent_worst(double bitrate) const { return 100.0 * bits_per_s_worst / bitrate; }
};
// The periodic messages of a profile at their GenMsgCycleTime.
BusLoad profile_bus_load(Profile profile);

}  // namespace strapdown::can
