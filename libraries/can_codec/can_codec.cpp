#include "libraries/can_codec/can_codec.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <limits>

namespace strapdown::can {
namespace {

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

BusLoad bus_load(std::span<const MessageSpec> messages) {
  BusLoad load;
  for (const MessageSpec& m : messages) {
    if (m.cycle_ms == 0) continue;
    const double rate = 1000.0 / m.cycle_ms;
    load.frames_per_s += rate;
    load.bits_per_s_nominal += rate * frame_bits_nominal(m.dlc);
    load.bits_per_s_worst += rate * frame_bits_worst(m.dlc);
  }
  return load;
}

}  // namespace strapdown::can
