// The node follows its DBC: this binary is the publisher, the node services and the GPS input
// compiled against tables generated from modified copies of dbc/*.dbc (modify_dbc.cmake: a frame
// ID, a factor, an offset and a length changed), and what it sends and accepts changes to match.
// The same sources built against the real DBC are tested in tests/can_publisher and
// tests/can_position_input, where the unmodified values hold.
#include <gtest/gtest.h>

#include "components/can_node_services/can_node_services.hpp"
#include "components/can_position_input/can_position_input.hpp"
#include "components/can_publisher/can_publisher.hpp"
#include "platform/sim/sim_clock.hpp"
#include "tests/support/memory_can_port.hpp"

using namespace strapdown;
using strapdown::testing::MemoryCanPort;
using strapdown::testing::frame_of;

namespace {

constexpr TimeNs kTick = 10 * kNsPerMs;

AttitudeSolution solution() {
  AttitudeSolution s;
  s.heading_mag_deg = 359.0;
  s.pitch_deg = 12.34;
  s.roll_deg = 12.34;
  s.acc_g = {0.0, 0.0, -1.0};
  s.attitude_valid = s.heading_valid = s.heading_true_valid = true;
  return s;
}

// Every frame one second of publishing at 100 Hz sends.
std::vector<CanFrame> publish_one_second(can::Profile profile) {
  SimClock clock;
  MemoryCanPort port(&clock);
  CanPublisher publisher(profile, 1, port, clock, kTick);
  for (int i = 0; i < 100; ++i) {
    publisher.publish(solution(), NodeStatus{});
    clock.advance_ns(kTick);
  }
  return port.sent;
}

const CanFrame* first_on(const std::vector<CanFrame>& frames, std::uint32_t id) {
  for (const CanFrame& f : frames) {
    if (f.id == id) return &f;
  }
  return nullptr;
}

std::uint32_t le_bits(const CanFrame& f, int from_byte, int bytes) {
  std::uint32_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | f.data[static_cast<std::size_t>(from_byte + i)];
  return v;
}

}  // namespace

TEST(CanFramesFromDbc, CanfixPitchGoesOutOnTheNewIdAtTheNewFactor) {
  const std::vector<CanFrame> sent = publish_one_second(can::Profile::kCanfix);
  EXPECT_EQ(first_on(sent, 384), nullptr);  // the stock ID is no longer used
  const CanFrame* pitch = first_on(sent, 400);
  ASSERT_NE(pitch, nullptr);
  EXPECT_EQ(pitch->dlc, 5);
  EXPECT_EQ(le_bits(*pitch, 3, 2), 617u);  // 12.34 deg / 0.02, rounded (the stock DBC: 1234)
}

TEST(CanFramesFromDbc, CanfixRollCarriesTheNewOffset) {
  const std::vector<CanFrame> sent = publish_one_second(can::Profile::kCanfix);  // outlives the pointer
  const CanFrame* roll = first_on(sent, 385);
  ASSERT_NE(roll, nullptr);
  EXPECT_EQ(le_bits(*roll, 3, 2), 234u);  // (12.34 - 10) / 0.01 (the stock DBC: 1234)
}

TEST(CanFramesFromDbc, CanfixHeadingIsPackedInTheNewLength) {
  const std::vector<CanFrame> sent = publish_one_second(can::Profile::kCanfix);  // outlives the pointer
  const CanFrame* heading = first_on(sent, 389);
  ASSERT_NE(heading, nullptr);
  // 359.0 deg / 0.1 = 3590 = 0xE06 in 12 bits: the top nibble of byte 4 stays clear.
  EXPECT_EQ(heading->data[3], 0x06);
  EXPECT_EQ(heading->data[4], 0x0E);
}

TEST(CanFramesFromDbc, CanaerospacePitchGoesOutOnTheNewId) {
  const std::vector<CanFrame> sent = publish_one_second(can::Profile::kCanaerospace);
  EXPECT_EQ(first_on(sent, 311), nullptr);
  const CanFrame* pitch = first_on(sent, 313);
  ASSERT_NE(pitch, nullptr);
  EXPECT_EQ(pitch->data[1], can::data_type::kFloat);
  EXPECT_NEAR(*can::decode_signal(can::cas::BodyPitchAngle::kBodyPitchAngle.layout, pitch->data.data(), 8), 12.34, 1e-5);
}

TEST(CanFramesFromDbc, GpsLatitudeIsReadAtTheNewFactorAndUtcOnTheNewId) {
  SimClock clock;
  PositionFix configured;
  CanPositionInput gps(configured, 2027.0, clock);
  // LONG 60 000 000: 60 deg at the modified 1e-6 (the stock 1e-7 would read 6 deg).
  EXPECT_TRUE(gps.consume(frame_of(1036, {1, can::data_type::kLong, 0, 0, 0x03, 0x93, 0x87, 0x00})));
  EXPECT_TRUE(gps.consume(frame_of(1037, {1, can::data_type::kFloat, 0, 0, 0x41, 0x20, 0x00, 0x00})));  // 10 deg
  PositionFix fix;
  ASSERT_TRUE(gps.latest(fix));
  EXPECT_DOUBLE_EQ(fix.lat_deg, 60.0);
  EXPECT_DOUBLE_EQ(fix.lon_deg, 10.0);
  EXPECT_FALSE(gps.consume(frame_of(1200, {1, can::data_type::kUchar4, 0, 0, 12, 0, 0, 0})));  // not consumed now
  EXPECT_TRUE(gps.consume(frame_of(1201, {1, can::data_type::kUchar4, 0, 0, 12, 0, 0, 0})));
  EXPECT_EQ(gps.counters().utc, 1u);
}

TEST(CanFramesFromDbc, TisAcceptsTheNewIdAndRefusesTheOldOne) {
  SimClock clock;
  MemoryCanPort port(&clock);
  CanPublisher publisher(can::Profile::kCanaerospace, 1, port, clock, kTick);
  CanNodeServices services(port, publisher);
  services.handle(frame_of(128, {1, can::data_type::kShort2, 5, 0, 0x01, 0x37, 0x00, 0xC8}));  // 311, 200 ms
  services.handle(frame_of(128, {1, can::data_type::kShort2, 5, 0, 0x01, 0x39, 0x00, 0xC8}));  // 313, 200 ms
  EXPECT_EQ(services.counters().tis_rejected, 1u);
  EXPECT_EQ(services.counters().tis_applied, 1u);
  EXPECT_EQ(publisher.interval_ms(313), 200u);
}
