// can_codec: one generic pack/unpack for every CAN signal, driven by the DBC's own description
// of it (SignalLayout: start bit, length, byte order, value type, factor, offset, range).
//
// The tables themselves are not here: libraries/can_frames holds them, generated at build time
// by tools/dbc_codegen from dbc/*.dbc. Scale and offset live in one place (SignalLayout);
// encoding rounds to nearest and clamps to the signal's range.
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

struct MessageSpec {
  std::uint32_t id = 0;          // with kCanExtendedFlag for a 29-bit ID
  std::string_view name;
  std::uint8_t dlc = 8;
  std::uint32_t cycle_ms = 0;    // BA_ "GenMsgCycleTime"; 0 = event-driven
  std::span<const SignalSpec> signals;

  const SignalSpec* find(std::string_view signal_name) const;
};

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
// The periodic messages of a table at their GenMsgCycleTime.
BusLoad bus_load(std::span<const MessageSpec> messages);

}  // namespace strapdown::can
