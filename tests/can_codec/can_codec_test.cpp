// The DBC tables and the generic codec: layouts, rounding, clamping, floats by their bits, the
// example frames of docs/can.md, our DBC reader against the tables, and the bus load.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>

#include "libraries/can_frames/can_frames.hpp"
#include "interfaces/flags.hpp"
#include "libraries/dbc_reader/dbc_reader.hpp"

using namespace strapdown;
using namespace strapdown::can;

namespace {
std::array<std::uint8_t, 8> bytes(std::initializer_list<std::uint8_t> b) {
  std::array<std::uint8_t, 8> out{};
  std::size_t i = 0;
  for (std::uint8_t x : b) out[i++] = x;
  return out;
}
double decode(const MessageSpec& m, std::string_view name, const std::array<std::uint8_t, 8>& data, std::uint8_t dlc) {
  return decode_signal(m.find(name)->layout, data.data(), dlc).value();
}
std::string camel(std::string_view snake) {
  std::string out;
  bool up = true;
  for (char c : snake) {
    if (c == '_') {
      up = true;
    } else {
      out += up ? static_cast<char>(c - 'a' + 'A') : c;
      up = false;
    }
  }
  return out;
}
}  // namespace

TEST(CanCodec, DecodesTheCanaerospacePitchExampleAsNodeOneFloatServiceZeroCodeSevenFivePointFiveDegrees) {
  const MessageSpec& m = *find_message(Profile::kCanaerospace, 311);
  const auto d = bytes({0x01, 0x02, 0x00, 0x07, 0x40, 0xB0, 0x00, 0x00});
  EXPECT_EQ(decode(m, "NodeId", d, 8), 1);
  EXPECT_EQ(decode(m, "DataType", d, 8), data_type::kFloat);
  EXPECT_EQ(decode(m, "ServiceCode", d, 8), 0);
  EXPECT_EQ(decode(m, "MessageCode", d, 8), 7);
  EXPECT_EQ(decode(m, "BodyPitchAngle", d, 8), 5.5);
}

TEST(CanCodec, DecodesTheCanfixPitchExampleAsNode129QualityBitMinus12Point34Degrees) {
  const MessageSpec& m = *find_message(Profile::kCanfix, 384);
  const auto d = bytes({0x81, 0x00, 0x02, 0x2E, 0xFB});
  EXPECT_EQ(decode(m, "NodeId", d, 5), 129);
  EXPECT_EQ(decode(m, "Quality", d, 5), 1);
  EXPECT_EQ(decode(m, "Failure", d, 5), 0);
  EXPECT_NEAR(decode(m, "PitchAngle", d, 5), -12.34, 1e-9);
}

TEST(CanCodec, EncodesTheExamplesBackToTheSameBytes) {
  const MessageSpec& pitch = *find_message(Profile::kCanaerospace, 311);
  std::array<std::uint8_t, 8> d{};
  for (auto [name, v] : {std::pair{"NodeId", 1.0}, {"DataType", 2.0}, {"ServiceCode", 0.0}, {"MessageCode", 7.0},
                         {"BodyPitchAngle", 5.5}}) {
    ASSERT_TRUE(encode_signal(pitch.find(name)->layout, v, d.data(), 8));
  }
  EXPECT_EQ(d, bytes({0x01, 0x02, 0x00, 0x07, 0x40, 0xB0, 0x00, 0x00}));
  const MessageSpec& fix = *find_message(Profile::kCanfix, 384);
  std::array<std::uint8_t, 8> f{};
  ASSERT_TRUE(encode_signal(fix.find("NodeId")->layout, 129, f.data(), 5));
  ASSERT_TRUE(encode_signal(fix.find("Quality")->layout, 1, f.data(), 5));
  ASSERT_TRUE(encode_signal(fix.find("PitchAngle")->layout, -12.34, f.data(), 5));
  EXPECT_EQ(f, bytes({0x81, 0x00, 0x02, 0x2E, 0xFB}));
}

TEST(CanCodec, EncodingRoundsToNearestNeverTruncates) {
  const SignalLayout s{0, 16, ByteOrder::kLittleEndian, ValueType::kUnsigned, 0.025, 0, 0, 0};
  EXPECT_EQ(physical_to_raw(s, 52.8), 2112u);  // 52.8 / 0.025 = 2111.9999999999995
  const SignalLayout t{0, 16, ByteOrder::kLittleEndian, ValueType::kSigned, 0.01, 0, -180, 180};
  EXPECT_EQ(physical_to_raw(t, -12.344), static_cast<std::uint64_t>(static_cast<std::uint16_t>(-1234)));
  EXPECT_EQ(physical_to_raw(t, -12.346), static_cast<std::uint64_t>(static_cast<std::uint16_t>(-1235)));
}

TEST(CanCodec, EncodingClampsToTheSignalRangeAndToTheRawType) {
  const MessageSpec& fix = *find_message(Profile::kCanfix, 384);
  const SignalLayout& pitch = fix.find("PitchAngle")->layout;  // [-180, 180]
  EXPECT_EQ(raw_to_physical(pitch, physical_to_raw(pitch, 500.0)), 180.0);
  EXPECT_EQ(raw_to_physical(pitch, physical_to_raw(pitch, -500.0)), -180.0);
  const SignalLayout unranged{0, 8, ByteOrder::kLittleEndian, ValueType::kUnsigned, 1, 0, 0, 0};
  EXPECT_EQ(physical_to_raw(unranged, 300.0), 255u);  // the raw type's limit
  EXPECT_EQ(physical_to_raw(unranged, -5.0), 0u);     // never a negative cast to unsigned
  const SignalLayout heading = find_message(Profile::kCanfix, 389)->find("Heading")->layout;
  EXPECT_EQ(physical_to_raw(heading, 359.97), 3599u);
}

TEST(CanCodec, SignedAnglesSignExtendAndFloatsMoveByTheirBits) {
  const SignalLayout& roll = find_message(Profile::kCanfix, 385)->find("RollAngle")->layout;
  std::array<std::uint8_t, 8> d{};
  ASSERT_TRUE(encode_signal(roll, -0.01, d.data(), 5));
  EXPECT_EQ(d[3], 0xFF);
  EXPECT_EQ(d[4], 0xFF);
  EXPECT_NEAR(*decode_signal(roll, d.data(), 5), -0.01, 1e-12);
  const SignalLayout& hdg = find_message(Profile::kCanaerospace, 321)->find("HeadingAngle")->layout;
  const float value = -123.456f;
  ASSERT_TRUE(encode_signal(hdg, value, d.data(), 8));
  EXPECT_EQ(extract_raw(hdg, d.data()), std::bit_cast<std::uint32_t>(value));
  EXPECT_EQ(*decode_signal(hdg, d.data(), 8), static_cast<double>(value));
}

TEST(CanCodec, EveryValueSignalRoundTripsWithinHalfItsResolution) {
  for (Profile p : {Profile::kCanaerospace, Profile::kCanfix}) {
    for (const MessageSpec& m : profile_messages(p)) {
      for (const SignalSpec& s : m.signals) {
        const SignalLayout& l = s.layout;
        const double lo = l.min < l.max ? l.min : 0, hi = l.min < l.max ? l.max : 1;
        for (double f : {0.0, 0.137, 0.5, 0.9, 1.0}) {
          const double v = lo + f * (hi - lo);
          std::array<std::uint8_t, 8> d{};
          ASSERT_TRUE(encode_signal(l, v, d.data(), m.dlc)) << m.name << "." << s.name;
          const double back = *decode_signal(l, d.data(), m.dlc);
          const double tolerance = l.type == ValueType::kFloat32 ? std::abs(v) * 1e-7 + 1e-30 : l.factor / 2 + 1e-9;
          EXPECT_NEAR(back, v, tolerance) << m.name << "." << s.name;
        }
      }
    }
  }
}

TEST(CanCodec, DecodingChecksTheLengthFirst) {
  const SignalLayout& pitch = find_message(Profile::kCanaerospace, 311)->find("BodyPitchAngle")->layout;
  const auto d = bytes({1, 2, 0, 7, 0x40, 0xB0, 0, 0});
  EXPECT_FALSE(decode_signal(pitch, d.data(), 7).has_value());
  EXPECT_FALSE(decode_signal(pitch, d.data(), 4).has_value());
  std::array<std::uint8_t, 8> out{};
  EXPECT_FALSE(encode_signal(pitch, 1.0, out.data(), 6));
  EXPECT_EQ(out, (std::array<std::uint8_t, 8>{}));
}

// Issue 11 changed the CAN-FIX half of this test deliberately: CAN-FIX node status follows the
// spec's layout (one parameter per message, its type in bytes 1-2), so the whole flag word is in
// the CANaerospace status frame and the CAN-FIX status word carries the 16 bits the spec allows
// (tests/can_publisher: CanfixNodeStatus...).
TEST(CanCodec, TheCanaerospaceStatusFrameCarriesEveryPipelineFlagAtItsBit) {
  const Profile p = Profile::kCanaerospace;
  const MessageSpec* status = find_message(p, cas::StrapdownStatusFlags::kFrameId);
  ASSERT_NE(status, nullptr);
  for (const FlagName& f : kFlagNames) {
    const SignalSpec* s = status->find(camel(f.name));
    ASSERT_NE(s, nullptr) << f.name;
    std::array<std::uint8_t, 8> d{};
    // Setting the bit's signal alone must put exactly that flag bit into the word.
    ASSERT_TRUE(encode_signal(s->layout, 1, d.data(), status->dlc));
    const std::uint32_t word =
        (std::uint32_t{d[4]} << 24) | (std::uint32_t{d[5]} << 16) | (std::uint32_t{d[6]} << 8) | d[7];
    EXPECT_EQ(word, f.bit) << f.name;
  }
  for (const char* counter : {"CanTxDropCount", "CanRxErrorCount", "CanBusOffCount", "OverrunActive", "QueueOverflowActive"}) {
    EXPECT_NE(status->find(counter) ? status->find(counter) : find_message(p, status->id + 1)->find(counter), nullptr);
  }
}

TEST(CanCodec, TheCanfixStatusWordHoldsTheSensorFlagsAtTheirBits) {
  const MessageSpec& status = fix::NodeSpecific::kFrame;
  for (const FlagName& f : kFlagNames) {
    if (f.bit > flag::kNoSample) continue;  // bits 0-12: the sensor and acquisition faults
    const SignalSpec* s = status.find("Status" + camel(f.name));
    ASSERT_NE(s, nullptr) << f.name;
    std::array<std::uint8_t, 8> d{};
    ASSERT_TRUE(encode_signal(s->layout, 1, d.data(), 5));  // the WORD message: DLC 5
    EXPECT_EQ(std::uint32_t{d[3]} | (std::uint32_t{d[4]} << 8), f.bit) << f.name;
  }
}

TEST(CanCodec, OurDbcReaderReadsTheDbcFilesBackAsTheTables) {
  for (auto [p, file] : {std::pair{Profile::kCanaerospace, "strapdown-canaerospace.dbc"}, {Profile::kCanfix, "strapdown-canfix.dbc"}}) {
    std::string error;
    const auto dbc = read_dbc_file(std::string(STRAPDOWN_SOURCE_DIR) + "/dbc/" + file, error);
    ASSERT_TRUE(dbc) << error;
    EXPECT_EQ(dbc->messages.size(), profile_messages(p).size()) << file;
    for (const MessageSpec& m : profile_messages(p)) {
      const DbcMessage* d = dbc->find(m.id);
      ASSERT_NE(d, nullptr) << m.name;
      EXPECT_EQ(d->name, m.name);
      EXPECT_EQ(d->dlc, m.dlc) << m.name;
      EXPECT_EQ(d->cycle_ms, m.cycle_ms) << m.name;
      ASSERT_EQ(d->signals.size(), m.signals.size()) << m.name;
      for (std::size_t i = 0; i < m.signals.size(); ++i) {
        const SignalSpec& s = m.signals[i];
        const DbcSignal& t = d->signals[i];
        const std::string where = std::string(m.name) + "." + std::string(s.name);
        EXPECT_EQ(t.name, s.name) << where;
        EXPECT_EQ(t.unit, s.unit) << where;
        EXPECT_EQ(t.mux, s.mux) << where;
        EXPECT_EQ(t.layout.start_bit, s.layout.start_bit) << where;
        EXPECT_EQ(t.layout.length_bits, s.layout.length_bits) << where;
        EXPECT_EQ(t.layout.order, s.layout.order) << where;
        EXPECT_EQ(t.layout.type, s.layout.type) << where;
        EXPECT_DOUBLE_EQ(t.layout.factor, s.layout.factor) << where;
        EXPECT_DOUBLE_EQ(t.layout.offset, s.layout.offset) << where;
        EXPECT_DOUBLE_EQ(t.layout.min, s.layout.min) << where;
        EXPECT_DOUBLE_EQ(t.layout.max, s.layout.max) << where;
      }
    }
  }
}

TEST(CanCodec, OurDbcReaderNamesTheLineOfAMalformedSignal) {
  std::string error;
  EXPECT_FALSE(parse_dbc("BO_ 311 P: 8 n\n SG_ P : 39|32@2- (1,0) [0|0] \"deg\" x\n", error));
  EXPECT_NE(error.find("line 2"), std::string::npos) << error;
  EXPECT_FALSE(parse_dbc("BO_ 311 P: 4 n\n SG_ P : 39|32@0- (1,0) [0|0] \"deg\" x\n", error));  // does not fit
}

TEST(CanCodec, FrameBitsAreTheReferenceFigures) {
  EXPECT_EQ(frame_bits_nominal(8), 111);
  EXPECT_EQ(frame_bits_worst(8), 135);
}

TEST(CanCodec, DefaultRatesStayUnderEightyPercentBusLoadDownTo125kWorstCase) {
  std::printf("bus load at the default rates (nominal / worst-case stuffed bits)\n");
  std::printf("%-13s %8s %10s %10s %10s %10s\n", "profile", "frames/s", "125k", "250k", "500k", "1M");
  for (Profile p : {Profile::kCanaerospace, Profile::kCanfix}) {
    const BusLoad load = profile_bus_load(p);
    std::printf("%-13s %8.1f", std::string(profile_name(p)).c_str(), load.frames_per_s);
    for (double rate : {125e3, 250e3, 500e3, 1e6}) {
      std::printf(" %4.1f/%4.1f%%", load.percent_nominal(rate), load.percent_worst(rate));
      EXPECT_LT(load.percent_worst(rate), 80.0) << profile_name(p) << " at " << rate;
    }
    std::printf("\n");
  }
  // Five attitude/acceleration frames and three body rates at 50 Hz, three heading frames at 20,
  // true heading at 10, variation at 1, three status frames at 2 (the table, gyro fitted).
  EXPECT_NEAR(profile_bus_load(Profile::kCanaerospace).frames_per_s, 8 * 50 + 3 * 20 + 10 + 1 + 3 * 2, 1e-9);
}
