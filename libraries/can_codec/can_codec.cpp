#include "libraries/can_codec/can_codec.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <limits>

namespace strapdown::can {
namespace {

// ---- table builders (the shapes of the two DBC files) ----------------------------------------
constexpr SignalLayout be(std::uint16_t start, std::uint8_t length, double min = 0, double max = 0,
                          ValueType type = ValueType::kUnsigned) {
  return {start, length, ByteOrder::kBigEndian, type, 1.0, 0.0, min, max};
}
constexpr SignalLayout le(std::uint16_t start, std::uint8_t length, double factor, double min, double max,
                          ValueType type = ValueType::kUnsigned) {
  return {start, length, ByteOrder::kLittleEndian, type, factor, 0.0, min, max};
}

// CANaerospace bytes 0-3: node ID, data type, service code, message code.
constexpr SignalSpec kNodeId{"NodeId", be(7, 8, 0, 255), ""};
constexpr SignalSpec kDataType{"DataType", be(15, 8, 0, 255), ""};
constexpr SignalSpec kServiceCode{"ServiceCode", be(23, 8, 0, 255), ""};
constexpr SignalSpec kMessageCode{"MessageCode", be(31, 8, 0, 255), ""};

constexpr std::array<SignalSpec, 5> cas_float(std::string_view name, double min, double max, std::string_view unit) {
  return {kNodeId, kDataType, kServiceCode, kMessageCode,
          SignalSpec{name, be(39, 32, min, max, ValueType::kFloat32), unit}};
}

constexpr auto kAccLong = cas_float("BodyLongitudinalAcceleration", -16, 16, "g");
constexpr auto kAccLat = cas_float("BodyLateralAcceleration", -16, 16, "g");
constexpr auto kAccNorm = cas_float("BodyNormalAcceleration", -16, 16, "g");
constexpr auto kPitch = cas_float("BodyPitchAngle", -90, 90, "deg");
constexpr auto kRoll = cas_float("BodyRollAngle", -180, 180, "deg");
constexpr auto kHeading = cas_float("HeadingAngle", -180, 180, "deg");
constexpr auto kHeadingRate = cas_float("HeadingRate", -1000, 1000, "deg/s");
constexpr auto kMagHeading = cas_float("MagneticHeading", 0, 360, "deg");
constexpr auto kMagVariation = cas_float("MagneticVariation", -180, 180, "deg");
constexpr auto kTrueHeading = cas_float("TrueHeading", -180, 180, "deg");

constexpr SignalSpec kServiceCodeMux{"ServiceCode", be(23, 8, 0, 255), "", kMultiplexor};
// Calibration over CAN (user-defined services 100-104, components/can_calibration_service):
// the start request's method, and the status word every calibration response carries (named
// here under service 101, status; the responses to 100 and 102-104 carry the same word).
constexpr std::array<SignalSpec, 7> kRequest{
    kNodeId, kDataType, kServiceCodeMux, kMessageCode,
    SignalSpec{"TisCanId", be(39, 16, 0, 2047), "", 5},
    SignalSpec{"TisInterval", be(55, 16, 0, 32767), "ms", 5},
    SignalSpec{"CalMethod", be(39, 8, 0, 255), "", 100}};
constexpr std::array<SignalSpec, 12> kResponse{
    kNodeId, kDataType, kServiceCodeMux, kMessageCode,
    SignalSpec{"IdsHardwareRevision", be(39, 8, 0, 255), "", 0},
    SignalSpec{"IdsSoftwareRevision", be(47, 8, 0, 255), "", 0},
    SignalSpec{"IdsIdDistribution", be(55, 8, 0, 255), "", 0},
    SignalSpec{"IdsHeaderType", be(63, 8, 0, 255), "", 0},
    SignalSpec{"CalState", be(39, 4, 0, 15), "", 101},
    SignalSpec{"CalCoverage", be(35, 7, 0, 100), "%", 101},
    SignalSpec{"CalSampleCount", be(44, 10, 0, 1023), "", 101},
    SignalSpec{"CalResidual", {50, 11, ByteOrder::kBigEndian, ValueType::kUnsigned, 0.1, 0.0, 0, 204.7}, "mG", 101}};

// Signal names of the flag bits, index = bit (interfaces/flags.hpp kFlagNames in CamelCase;
// tests/can_codec checks the correspondence).
constexpr std::array<std::string_view, 23> kFlagSignals{
    "MagSaturated", "MagNotFinite", "MagStuck", "MagOutOfRange", "AccSaturated", "AccNotFinite",
    "AccStuck", "AccOutOfRange", "TempInvalid", "StrapFault", "AdcFault", "OffsetDrift",
    "NoSample", "PitchLimit", "AccelGate", "TurnGate", "HoldOff", "MagDisturbance",
    "Blackout", "Caution", "Uncalibrated", "ModelExpired", "NoPosition"};

constexpr std::array<SignalSpec, 4 + kFlagSignals.size()> cas_flags() {
  std::array<SignalSpec, 4 + kFlagSignals.size()> out{kNodeId, kDataType, kServiceCode, kMessageCode};
  for (std::size_t n = 0; n < kFlagSignals.size(); ++n) {
    // Bit n of the big-endian ULONG in bytes 4-7 sits in byte 7 - n/8.
    const auto start = static_cast<std::uint16_t>((7 - n / 8) * 8 + n % 8);
    out[4 + n] = SignalSpec{kFlagSignals[n], be(start, 1, 0, 1), ""};
  }
  return out;
}
constexpr auto kCasFlags = cas_flags();

constexpr std::array<SignalSpec, 12> kCasCounters{
    kNodeId, kDataType, kServiceCode, kMessageCode,
    SignalSpec{"CanTxDropCount", be(39, 8, 0, 255), "frames"},
    SignalSpec{"CanRxErrorCount", be(47, 8, 0, 255), "errors"},
    SignalSpec{"CanBusOffCount", be(55, 8, 0, 255), "events"},
    SignalSpec{"OverrunActive", be(56, 1, 0, 1), ""},
    SignalSpec{"QueueOverflowActive", be(57, 1, 0, 1), ""},
    SignalSpec{"HeadingValid", be(58, 1, 0, 1), ""},
    SignalSpec{"AttitudeValid", be(59, 1, 0, 1), ""},
    SignalSpec{"TrueHeadingValid", be(60, 1, 0, 1), ""}};

constexpr std::array<MessageSpec, 14> kCanaerospace{{
    {300, "BodyLongitudinalAcceleration", 8, 20, kAccLong, Quantity::kAccLongitudinal_g},
    {301, "BodyLateralAcceleration", 8, 20, kAccLat, Quantity::kAccLateral_g},
    {302, "BodyNormalAcceleration", 8, 20, kAccNorm, Quantity::kAccNormal_g},
    {311, "BodyPitchAngle", 8, 20, kPitch, Quantity::kPitch_deg},
    {312, "BodyRollAngle", 8, 20, kRoll, Quantity::kRoll_deg},
    {321, "HeadingAngle", 8, 50, kHeading, Quantity::kHeading180_deg},
    {327, "HeadingRate", 8, 50, kHeadingRate, Quantity::kHeadingRate_deg_s},
    {1069, "MagneticHeading", 8, 50, kMagHeading, Quantity::kHeadingMag_deg},
    {1121, "MagneticVariation", 8, 1000, kMagVariation, Quantity::kDeclination_deg},
    {1133, "TrueHeading", 8, 100, kTrueHeading, Quantity::kHeadingTrue180_deg},
    {128, "NodeServiceRequest", 8, 0, kRequest, Quantity::kServiceRequest},
    {129, "NodeServiceResponse", 8, 0, kResponse, Quantity::kServiceResponse},
    {1800, "StrapdownStatusFlags", 8, 500, kCasFlags, Quantity::kStatusFlags},
    {1801, "StrapdownStatusCounters", 8, 500, kCasCounters, Quantity::kStatusCounters},
}};

// CAN-FIX bytes 0-2: node ID, index, function/status bits; value little-endian from byte 3.
constexpr std::array<SignalSpec, 7> fix_value(std::string_view name, ValueType type, double factor, double min,
                                              double max, std::string_view unit) {
  return {SignalSpec{"NodeId", le(0, 8, 1, 0, 255), ""},
          SignalSpec{"Index", le(8, 8, 1, 0, 255), ""},
          SignalSpec{"Annunciate", le(16, 1, 1, 0, 1), ""},
          SignalSpec{"Quality", le(17, 1, 1, 0, 1), ""},
          SignalSpec{"Failure", le(18, 1, 1, 0, 1), ""},
          SignalSpec{"Meta", le(20, 4, 1, 0, 15), ""},
          SignalSpec{name, le(24, 16, factor, min, max, type), unit}};
}
constexpr auto kFixPitch = fix_value("PitchAngle", ValueType::kSigned, 0.01, -180, 180, "deg");
constexpr auto kFixRoll = fix_value("RollAngle", ValueType::kSigned, 0.01, -180, 180, "deg");
constexpr auto kFixHeading = fix_value("Heading", ValueType::kUnsigned, 0.1, 0, 359.9, "deg");
constexpr auto kFixNormal = fix_value("NormalAcceleration", ValueType::kSigned, 0.001, -32.767, 32.767, "g");
constexpr auto kFixLateral = fix_value("LateralAcceleration", ValueType::kSigned, 0.001, -32.767, 32.767, "g");
constexpr auto kFixLong = fix_value("LongitudinalAcceleration", ValueType::kSigned, 0.001, -32.767, 32.767, "g");
constexpr auto kFixTurn = fix_value("TurnRate", ValueType::kSigned, 0.1, -3276.7, 3276.7, "deg/s");

constexpr std::array<SignalSpec, 1 + kFlagSignals.size() + 8> fix_status() {
  std::array<SignalSpec, 1 + kFlagSignals.size() + 8> out{};
  out[0] = SignalSpec{"ControlCode", le(0, 8, 1, 0, 255), ""};
  for (std::size_t n = 0; n < kFlagSignals.size(); ++n) {
    out[1 + n] = SignalSpec{kFlagSignals[n], le(static_cast<std::uint16_t>(8 + n), 1, 1, 0, 1), ""};
  }
  std::size_t i = 1 + kFlagSignals.size();
  out[i++] = SignalSpec{"CanTxDropCount", le(32, 8, 1, 0, 255), "frames"};
  out[i++] = SignalSpec{"CanRxErrorCount", le(40, 8, 1, 0, 255), "errors"};
  out[i++] = SignalSpec{"CanBusOffCount", le(48, 8, 1, 0, 255), "events"};
  out[i++] = SignalSpec{"OverrunActive", le(56, 1, 1, 0, 1), ""};
  out[i++] = SignalSpec{"QueueOverflowActive", le(57, 1, 1, 0, 1), ""};
  out[i++] = SignalSpec{"HeadingValid", le(58, 1, 1, 0, 1), ""};
  out[i++] = SignalSpec{"AttitudeValid", le(59, 1, 1, 0, 1), ""};
  out[i++] = SignalSpec{"TrueHeadingValid", le(60, 1, 1, 0, 1), ""};
  return out;
}
constexpr auto kFixStatus = fix_status();

constexpr std::array<MessageSpec, 8> kCanfix{{
    {384, "PitchAngle", 5, 50, kFixPitch, Quantity::kPitch_deg},
    {385, "RollAngle", 5, 50, kFixRoll, Quantity::kRoll_deg},
    {389, "Heading", 5, 100, kFixHeading, Quantity::kHeadingMag_deg},
    {394, "NormalAcceleration", 5, 100, kFixNormal, Quantity::kAccNormal_g},
    {395, "LateralAcceleration", 5, 100, kFixLateral, Quantity::kAccLateral_g},
    {396, "LongitudinalAcceleration", 5, 100, kFixLong, Quantity::kAccLongitudinal_g},
    {1027, "TurnRate", 5, 100, kFixTurn, Quantity::kHeadingRate_deg_s},
    {kCanfixNodeSpecificBase + 1, "NodeStatus", 8, 1000, kFixStatus, Quantity::kStatusFlags},
}};

// Positions of a signal's bits, MSB first for big-endian and LSB first for little-endian, in
// the DBC's numbering (byte * 8 + bit within the byte).
template <typename Visit>
void for_each_bit(const SignalLayout& s, Visit visit) {
  if (s.order == ByteOrder::kLittleEndian) {
    for (int k = 0; k < s.length_bits; ++k) visit(s.start_bit + k, k);
  } else {
    int pos = s.start_bit;
    for (int k = s.length_bits - 1; k >= 0; --k) {
      visit(pos, k);
      pos = (pos % 8 == 0) ? pos + 15 : pos - 1;  // Motorola: leave the byte at bit 0, enter the next at bit 7
    }
  }
}

std::uint64_t low_mask(int bits) { return bits >= 64 ? ~0ull : (1ull << bits) - 1; }

}  // namespace

const SignalSpec* MessageSpec::find(std::string_view signal_name) const {
  for (const SignalSpec& s : signals) {
    if (s.name == signal_name) return &s;
  }
  return nullptr;
}

std::span<const MessageSpec> profile_messages(Profile profile) {
  if (profile == Profile::kCanfix) return kCanfix;
  return kCanaerospace;
}

const MessageSpec* find_message(Profile profile, std::uint32_t id) {
  for (const MessageSpec& m : profile_messages(profile)) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

std::optional<Profile> profile_from_name(std::string_view name) {
  if (name == "canaerospace") return Profile::kCanaerospace;
  if (name == "canfix") return Profile::kCanfix;
  return std::nullopt;
}

std::string_view profile_name(Profile profile) {
  return profile == Profile::kCanfix ? "canfix" : "canaerospace";
}

bool signal_fits(const SignalLayout& s, std::uint8_t dlc) {
  if (s.length_bits == 0 || s.length_bits > 64 || dlc > 8) return false;
  if (s.type == ValueType::kFloat32 && s.length_bits != 32) return false;
  bool fits = true;
  for_each_bit(s, [&](int pos, int) { fits = fits && pos >= 0 && pos < dlc * 8; });
  return fits;
}

std::uint64_t extract_raw(const SignalLayout& s, const std::uint8_t* data) {
  std::uint64_t raw = 0;
  for_each_bit(s, [&](int pos, int k) {
    if ((data[pos / 8] >> (pos % 8)) & 1u) raw |= 1ull << k;
  });
  return raw;
}

void insert_raw(const SignalLayout& s, std::uint64_t raw, std::uint8_t* data) {
  for_each_bit(s, [&](int pos, int k) {
    const auto bit = static_cast<std::uint8_t>(1u << (pos % 8));
    if ((raw >> k) & 1u) {
      data[pos / 8] = static_cast<std::uint8_t>(data[pos / 8] | bit);
    } else {
      data[pos / 8] = static_cast<std::uint8_t>(data[pos / 8] & ~bit);
    }
  });
}

std::uint64_t physical_to_raw(const SignalLayout& s, double value) {
  if (s.min < s.max && !std::isnan(value)) value = std::fmin(std::fmax(value, s.min), s.max);
  if (s.type == ValueType::kFloat32) {
    return std::bit_cast<std::uint32_t>(static_cast<float>(value));
  }
  if (std::isnan(value)) return 0;
  const double scaled = std::round((value - s.offset) / s.factor);
  const int n = s.length_bits;
  if (s.type == ValueType::kSigned) {
    const double lo = -std::ldexp(1.0, n - 1), hi = std::ldexp(1.0, n - 1) - 1.0;
    const auto raw = static_cast<std::int64_t>(std::fmin(std::fmax(scaled, lo), hi));
    return static_cast<std::uint64_t>(raw) & low_mask(n);  // two's complement in n bits
  }
  const double hi = std::ldexp(1.0, n) - 1.0;
  return static_cast<std::uint64_t>(std::fmin(std::fmax(scaled, 0.0), hi));
}

double raw_to_physical(const SignalLayout& s, std::uint64_t raw) {
  if (s.type == ValueType::kFloat32) {
    return static_cast<double>(std::bit_cast<float>(static_cast<std::uint32_t>(raw)));
  }
  raw &= low_mask(s.length_bits);
  double value = 0.0;
  if (s.type == ValueType::kSigned && s.length_bits < 64 && ((raw >> (s.length_bits - 1)) & 1u)) {
    value = static_cast<double>(static_cast<std::int64_t>(raw | ~low_mask(s.length_bits)));
  } else if (s.type == ValueType::kSigned) {
    value = static_cast<double>(static_cast<std::int64_t>(raw));
  } else {
    value = static_cast<double>(raw);
  }
  return value * s.factor + s.offset;
}

bool encode_signal(const SignalLayout& s, double value, std::uint8_t* data, std::uint8_t dlc) {
  if (!signal_fits(s, dlc)) return false;
  insert_raw(s, physical_to_raw(s, value), data);
  return true;
}

std::optional<double> decode_signal(const SignalLayout& s, const std::uint8_t* data, std::uint8_t dlc) {
  if (!signal_fits(s, dlc)) return std::nullopt;
  return raw_to_physical(s, extract_raw(s, data));
}

int frame_bits_nominal(std::uint8_t dlc) { return 47 + 8 * dlc; }
int frame_bits_worst(std::uint8_t dlc) { return frame_bits_nominal(dlc) + (34 + 8 * dlc - 1) / 4; }

BusLoad profile_bus_load(Profile profile) {
  BusLoad load;
  for (const MessageSpec& m : profile_messages(profile)) {
    if (m.cycle_ms == 0) continue;
    const double rate = 1000.0 / m.cycle_ms;
    load.frames_per_s += rate;
    load.bits_per_s_nominal += rate * frame_bits_nominal(m.dlc);
    load.bits_per_s_worst += rate * frame_bits_worst(m.dlc);
  }
  return load;
}

}  // namespace strapdown::can
