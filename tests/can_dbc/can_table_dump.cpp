// Dumps the node's CAN tables (libraries/can_codec) as JSON, with one frame per message encoded
// by our codec, so that check_dbc.py can hold them against the DBC files as python3-canmatrix
// reads them.
#include <cmath>
#include <cstdio>
#include <string>

#include "libraries/can_frames/can_frames.hpp"

using namespace strapdown::can;

namespace {
const char* order_name(ByteOrder o) { return o == ByteOrder::kLittleEndian ? "little" : "big"; }
const char* type_name(ValueType t) {
  return t == ValueType::kFloat32 ? "float32" : t == ValueType::kSigned ? "signed" : "unsigned";
}
// A value inside the signal's range that exercises most bits (and a sign where there is one).
double sample_value(const SignalSpec& s, int salt) {
  const SignalLayout& l = s.layout;
  const double lo = l.min < l.max ? l.min : 0.0;
  const double hi = l.min < l.max ? l.max : std::ldexp(1.0, l.length_bits > 16 ? 16 : l.length_bits) - 1;
  const double f = std::fmod(0.3141 + 0.2718 * salt, 1.0);
  double v = lo + f * (hi - lo);
  if (l.type != ValueType::kFloat32) v = std::round((v - l.offset) / l.factor) * l.factor + l.offset;
  return v;
}
}  // namespace

int main() {
  std::printf("{\n");
  bool first_profile = true;
  for (Profile p : {Profile::kCanaerospace, Profile::kCanfix}) {
    std::printf("%s\"%s\": [\n", first_profile ? "" : ",\n", std::string(profile_name(p)).c_str());
    first_profile = false;
    bool first_message = true;
    for (const MessageSpec& m : profile_messages(p)) {
      std::printf("%s  {\"id\": %u, \"name\": \"%.*s\", \"dlc\": %u, \"cycle_ms\": %u, \"signals\": [\n",
                  first_message ? "" : ",\n", m.id, static_cast<int>(m.name.size()), m.name.data(), m.dlc, m.cycle_ms);
      first_message = false;
      // The frame: the multiplexor (if any) gets its first multiplexed value; the other
      // multiplexed signals are left out, as a receiver would see them.
      int mux_value = -1;
      for (const SignalSpec& s : m.signals) {
        if (s.mux >= 0) {
          mux_value = s.mux;
          break;
        }
      }
      std::uint8_t data[8] = {};
      int salt = static_cast<int>(m.id);
      bool first_signal = true;
      // Encoded first, decoded after from the whole frame (signals of one multiplexor value may
      // share bits: the CAN-FIX node status word and counters).
      for (const SignalSpec& s : m.signals) {
        const bool present = s.mux == kNotMultiplexed || s.mux == kMultiplexor || s.mux == mux_value;
        if (present) encode_signal(s.layout, s.mux == kMultiplexor ? mux_value : sample_value(s, ++salt), data, m.dlc);
      }
      for (const SignalSpec& s : m.signals) {
        const bool present = s.mux == kNotMultiplexed || s.mux == kMultiplexor || s.mux == mux_value;
        const double value = present ? *decode_signal(s.layout, data, m.dlc) : 0.0;
        std::printf("%s    {\"name\": \"%.*s\", \"start_bit\": %u, \"length\": %u, \"order\": \"%s\", \"type\": \"%s\", "
                    "\"factor\": %.17g, \"offset\": %.17g, \"min\": %.17g, \"max\": %.17g, \"unit\": \"%.*s\", "
                    "\"mux\": %d, \"present\": %s, \"value\": %.17g}",
                    first_signal ? "" : ",\n", static_cast<int>(s.name.size()), s.name.data(), s.layout.start_bit,
                    s.layout.length_bits, order_name(s.layout.order), type_name(s.layout.type), s.layout.factor,
                    s.layout.offset, s.layout.min, s.layout.max, static_cast<int>(s.unit.size()), s.unit.data(), s.mux,
                    present ? "true" : "false", value);
        first_signal = false;
      }
      std::printf("\n  ], \"frame\": \"");
      for (int i = 0; i < m.dlc; ++i) std::printf("%02X", data[i]);
      std::printf("\"}");
    }
    std::printf("\n]");
  }
  std::printf("\n}\n");
  return 0;
}
