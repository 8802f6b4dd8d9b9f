// can_position_input: GPS latitude/longitude/height and UTC frames from the bus as the position
// the geomagnetic monitor reads.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>

#include "libraries/can_frames/can_frames.hpp"
#include "components/can_node_services/can_node_services.hpp"
#include "components/can_publisher/can_publisher.hpp"
#include "components/can_position_input/can_position_input.hpp"
#include "components/geomagnetic_monitor/geomagnetic_monitor.hpp"
#include "platform/linux/geomagnetic_files.hpp"
#include "platform/sim/sim_clock.hpp"
#include "tests/support/memory_can_port.hpp"

using namespace strapdown;
using strapdown::testing::MemoryCanPort;

namespace {
CanFrame word_frame(std::uint32_t id, std::uint8_t type, std::uint32_t word, std::uint8_t service = 0) {
  CanFrame f;
  f.id = id;
  f.dlc = 8;
  f.data = {7, type, service, 0, static_cast<std::uint8_t>(word >> 24), static_cast<std::uint8_t>(word >> 16),
            static_cast<std::uint8_t>(word >> 8), static_cast<std::uint8_t>(word)};
  return f;
}
CanFrame float_frame(std::uint32_t id, float value) {
  return word_frame(id, can::data_type::kFloat, std::bit_cast<std::uint32_t>(value));
}
CanFrame long_frame(std::uint32_t id, std::int32_t value) {
  return word_frame(id, can::data_type::kLong, static_cast<std::uint32_t>(value));
}
CanFrame utc_frame(int h, int m, int s) {
  return word_frame(CanPositionInput::kUtcId, can::data_type::kUchar4,
                    (static_cast<std::uint32_t>(h) << 24) | (static_cast<std::uint32_t>(m) << 16) |
                        (static_cast<std::uint32_t>(s) << 8));
}
PositionFix configured_fix() { return PositionFix{45.0, 10.0, 300.0, 2026.5, true}; }
}  // namespace

TEST(CanPositionInput, FloatLatitudeAndLongitudeMakeAFixInDegrees) {
  SimClock clock;
  CanPositionInput in(PositionFix{}, 2026.5, clock);
  PositionFix fix;
  EXPECT_FALSE(in.latest(fix));
  EXPECT_TRUE(in.consume(float_frame(1036, -43.5f)));
  EXPECT_FALSE(in.latest(fix)) << "latitude alone is no fix";
  EXPECT_TRUE(in.consume(float_frame(1037, 172.625f)));
  ASSERT_TRUE(in.latest(fix));
  EXPECT_TRUE(fix.valid);
  EXPECT_DOUBLE_EQ(fix.lat_deg, -43.5);
  EXPECT_DOUBLE_EQ(fix.lon_deg, 172.625);
  EXPECT_DOUBLE_EQ(fix.decimal_year, 2026.5);
  EXPECT_TRUE(in.has_gps());
}

TEST(CanPositionInput, LongLatitudeLongitudeAreDegreesTimesTenToTheSevenAndLongHeightIsMillimetres) {
  SimClock clock;
  CanPositionInput in(PositionFix{}, 2026.5, clock);
  in.consume(long_frame(1036, 515012345));    // 51.5012345 N
  in.consume(long_frame(1037, -1234567));     // 0.1234567 W
  in.consume(long_frame(1038, 1234567));      // 1234.567 m
  PositionFix fix;
  ASSERT_TRUE(in.latest(fix));
  EXPECT_NEAR(fix.lat_deg, 51.5012345, 1e-9);
  EXPECT_NEAR(fix.lon_deg, -0.1234567, 1e-9);
  EXPECT_NEAR(fix.alt_m, 1234.567, 1e-9);
  in.consume(float_frame(1038, 250.5f));
  ASSERT_TRUE(in.latest(fix));
  EXPECT_DOUBLE_EQ(fix.alt_m, 250.5);
  in.consume(float_frame(1037, 350.0f));      // 0-360 convention: 10 W
  ASSERT_TRUE(in.latest(fix));
  EXPECT_DOUBLE_EQ(fix.lon_deg, -10.0);
}

TEST(CanPositionInput, WrongLengthWrongTypeNotGoodAndOutOfRangeAreCountedAndIgnored) {
  SimClock clock;
  CanPositionInput in(PositionFix{}, 2026.5, clock);
  in.consume(float_frame(1036, 10.0f));
  in.consume(float_frame(1037, 20.0f));
  CanFrame short_frame = float_frame(1036, 60.0f);
  short_frame.dlc = 7;
  EXPECT_TRUE(in.consume(short_frame));
  EXPECT_TRUE(in.consume(word_frame(1036, can::data_type::kUlong, 5)));
  EXPECT_TRUE(in.consume(word_frame(1037, can::data_type::kShort2, 5)));
  EXPECT_TRUE(in.consume(word_frame(1038, can::data_type::kUchar4, 5)));
  EXPECT_TRUE(in.consume(word_frame(1036, can::data_type::kFloat, std::bit_cast<std::uint32_t>(60.0f), 3)));
  EXPECT_TRUE(in.consume(float_frame(1036, 91.0f)));
  EXPECT_TRUE(in.consume(float_frame(1037, std::nanf(""))));
  EXPECT_TRUE(in.consume(float_frame(1038, 1e7f)));
  EXPECT_TRUE(in.consume(word_frame(1200, can::data_type::kFloat, 0)));
  EXPECT_TRUE(in.consume(utc_frame(24, 0, 0)));
  const CanPositionCounters& c = in.counters();
  EXPECT_EQ(c.wrong_length, 1u);
  EXPECT_EQ(c.wrong_type, 4u);
  EXPECT_EQ(c.not_good, 1u);
  EXPECT_EQ(c.out_of_range, 4u);
  EXPECT_EQ(in.rejected(), 10u);
  PositionFix fix;
  ASSERT_TRUE(in.latest(fix));
  EXPECT_DOUBLE_EQ(fix.lat_deg, 10.0);  // nothing of the bad frames got in
  EXPECT_DOUBLE_EQ(fix.lon_deg, 20.0);
  EXPECT_FALSE(in.consume(float_frame(1039, 1.0f))) << "ground speed is not ours";
}

TEST(CanPositionInput, BeforeAnyGpsTheConfiguredPositionIsUsed) {
  SimClock clock;
  CanPositionInput in(configured_fix(), 2026.5, clock);
  PositionFix fix;
  ASSERT_TRUE(in.latest(fix));
  EXPECT_DOUBLE_EQ(fix.lat_deg, 45.0);
  EXPECT_DOUBLE_EQ(fix.alt_m, 300.0);
  EXPECT_FALSE(in.has_gps());
}

TEST(CanPositionInput, GpsSilentForTwoSecondsIsStaleAndAfterTheHoldTimeThePositionIsGoneNotTheConfiguredOne) {
  SimClock clock;
  CanPositionInput in(configured_fix(), 2026.5, clock, 60.0);
  in.consume(float_frame(1036, -10.0f));
  in.consume(float_frame(1037, -20.0f));
  PositionFix fix;
  clock.set_ns(from_seconds(1.0));
  ASSERT_TRUE(in.latest(fix));
  EXPECT_FALSE(in.stale());
  clock.set_ns(from_seconds(30.0));
  ASSERT_TRUE(in.latest(fix));
  EXPECT_TRUE(in.stale());
  EXPECT_DOUBLE_EQ(fix.lat_deg, -10.0) << "the last fix is kept while held";
  clock.set_ns(from_seconds(61.0));
  EXPECT_FALSE(in.latest(fix)) << "lost: no position (not the configured place we flew away from)";
  EXPECT_EQ(in.counters().losses, 1u);
  in.consume(float_frame(1036, -11.0f));
  EXPECT_FALSE(in.latest(fix)) << "a new fix needs latitude and longitude again";
  in.consume(float_frame(1037, -21.0f));
  ASSERT_TRUE(in.latest(fix));
  EXPECT_DOUBLE_EQ(fix.lat_deg, -11.0);
}

TEST(CanPositionInput, UtcPastMidnightAdvancesTheConfiguredDateByOneDay) {
  SimClock clock;
  CanPositionInput in(configured_fix(), 2026.5, clock);
  in.consume(utc_frame(23, 59, 58));
  in.consume(utc_frame(23, 59, 59));
  PositionFix fix;
  ASSERT_TRUE(in.latest(fix));
  EXPECT_DOUBLE_EQ(fix.decimal_year, 2026.5);
  in.consume(utc_frame(0, 0, 1));
  ASSERT_TRUE(in.latest(fix));
  EXPECT_NEAR(fix.decimal_year, 2026.5 + 1.0 / 365.2425, 1e-12);
  EXPECT_EQ(in.counters().day_rollovers, 1u);
  EXPECT_EQ(in.counters().utc, 3u);
}

TEST(CanPositionInput, TheNodeServicesHandGpsFramesFromThePortToTheInput) {
  SimClock clock;
  MemoryCanPort port;
  CanPublisher publisher(can::Profile::kCanaerospace, 1, port, clock, 10 * kNsPerMs);
  CanNodeServices services(port, publisher);
  CanPositionInput in(PositionFix{}, 2026.5, clock);
  ASSERT_TRUE(services.add_consumer(in));
  port.inbox.push_back(float_frame(1036, 1.0f));
  port.inbox.push_back(float_frame(1037, 2.0f));
  port.inbox.push_back(float_frame(1039, 3.0f));
  services.run(FrameContext{});
  PositionFix fix;
  ASSERT_TRUE(in.latest(fix));
  EXPECT_DOUBLE_EQ(fix.lon_deg, 2.0);
  EXPECT_EQ(services.counters().ignored, 1u);
}

TEST(CanPositionInput, AGpsMoveRecomputesTheDeclination) {
  NodeConfig config;
  GeomagneticModel::LoadResult loaded = load_geomagnetic_model(config.geomagnetic);
  ASSERT_TRUE(loaded.model) << loaded.error;
  SimClock clock;
  CanPositionInput in(PositionFix{}, 2026.5, clock);
  SolutionQueue a, b;
  GeomagneticMonitor monitor(config.geomagnetic, config.monitor, config.attitude, loaded.model.get(), &in, a, b);
  AttitudeSolution s;
  monitor.assess(s);
  EXPECT_TRUE(s.flags & flag::kNoPosition);
  in.consume(float_frame(1036, 45.0f));
  in.consume(float_frame(1037, 10.0f));
  s = AttitudeSolution{};
  s.time_ns = from_seconds(1.0);
  monitor.assess(s);
  EXPECT_FALSE(s.flags & flag::kNoPosition);
  const double before = s.declination_deg;
  EXPECT_NEAR(before, loaded.model->evaluate(2026.5, 45.0, 10.0, 0.0).declination_deg, 1e-9);
  in.consume(float_frame(1036, 60.0f));   // to 60 N 150 W: a very different declination
  in.consume(float_frame(1037, -150.0f));
  s = AttitudeSolution{};
  s.time_ns = from_seconds(2.0);
  monitor.assess(s);
  EXPECT_NEAR(s.declination_deg, loaded.model->evaluate(2026.5, 60.0, -150.0, 0.0).declination_deg, 1e-9);
  EXPECT_GT(std::abs(s.declination_deg - before), 5.0);
  EXPECT_EQ(monitor.counters().evaluation_count, 2);
}

// ---- issue 11: every type CANaerospace V1.7 lists for 1036/1037, and UTC as CHAR4 -------------

namespace {
CanFrame coded(CanFrame f, std::uint8_t message_code) {
  f.data[3] = message_code;
  return f;
}
std::pair<CanFrame, CanFrame> double_halves(std::uint32_t id, double deg, std::uint8_t code) {
  const auto bits = std::bit_cast<std::uint64_t>(deg);
  return {coded(word_frame(id, can::data_type::kDoubleH, static_cast<std::uint32_t>(bits >> 32)), code),
          coded(word_frame(id, can::data_type::kDoubleL, static_cast<std::uint32_t>(bits)),
                static_cast<std::uint8_t>(code + 1))};
}
CanFrame short2_frame(std::uint32_t id, std::int16_t value, std::int16_t scale) {
  return word_frame(id, can::data_type::kShort2,
                    (static_cast<std::uint32_t>(static_cast<std::uint16_t>(value)) << 16) | static_cast<std::uint16_t>(scale));
}
}  // namespace

TEST(CanPositionInput, ADoubleFromItsTwoHalvesInEitherOrderIsTheFullPrecisionPosition) {
  SimClock clock;
  CanPositionInput in(PositionFix{}, 2026.5, clock);
  const auto [lat_high, lat_low] = double_halves(1036, 47.397742123456, 10);
  const auto [lon_high, lon_low] = double_halves(1037, 8.545594987654, 200);
  EXPECT_TRUE(in.consume(lat_high));
  EXPECT_TRUE(in.consume(lat_low));
  EXPECT_TRUE(in.consume(lon_low));  // low half first
  EXPECT_TRUE(in.consume(lon_high));
  PositionFix fix;
  ASSERT_TRUE(in.latest(fix));
  EXPECT_EQ(fix.lat_deg, 47.397742123456);
  EXPECT_EQ(fix.lon_deg, 8.545594987654);
}

TEST(CanPositionInput, HalvesOfDifferentDoublesAreNeverJoined) {
  SimClock clock;
  CanPositionInput in(PositionFix{}, 2026.5, clock);
  const auto [high_a, low_a] = double_halves(1036, 10.0, 10);
  const auto [high_b, low_b] = double_halves(1036, 80.0, 20);
  in.consume(high_a);
  in.consume(low_b);  // message codes 10 and 21: not one frame apart
  EXPECT_EQ(in.counters().latitude, 0u);
  in.consume(high_b);  // 20 and 21: the pair of 80 deg
  EXPECT_EQ(in.counters().latitude, 1u);
  in.consume(float_frame(1037, 5.0f));
  PositionFix fix;
  ASSERT_TRUE(in.latest(fix));
  EXPECT_EQ(fix.lat_deg, 80.0);
}

TEST(CanPositionInput, Short2LatitudeIsItsValueScaledToTheMaximumItCarries) {
  SimClock clock;
  CanPositionInput in(PositionFix{}, 2026.5, clock);
  EXPECT_TRUE(in.consume(short2_frame(1036, 16384, 90)));  // 16384 of 32767 at a 90 deg scale
  EXPECT_TRUE(in.consume(float_frame(1037, 5.0f)));
  PositionFix fix;
  ASSERT_TRUE(in.latest(fix));
  EXPECT_NEAR(fix.lat_deg, 16384.0 * 90.0 / 32767.0, 1e-12);
  EXPECT_TRUE(in.consume(short2_frame(1036, 100, 0)));  // no scale: out of range, not 0 deg
  EXPECT_EQ(in.counters().out_of_range, 1u);
}

TEST(CanPositionInput, ShortLongitudeSpansPlusMinus180Degrees) {
  SimClock clock;
  CanPositionInput in(PositionFix{}, 2026.5, clock);
  CanFrame lon = word_frame(1037, can::data_type::kShort, static_cast<std::uint32_t>(static_cast<std::uint16_t>(-16384)) << 16);
  EXPECT_TRUE(in.consume(float_frame(1036, 5.0f)));
  EXPECT_TRUE(in.consume(lon));
  PositionFix fix;
  ASSERT_TRUE(in.latest(fix));
  EXPECT_NEAR(fix.lon_deg, -16384.0 * 180.0 / 32767.0, 1e-9);
  // SHORT is the spec's type for longitude only; SHORT2 for latitude only.
  EXPECT_TRUE(in.consume(word_frame(1036, can::data_type::kShort, 0x40000000)));
  EXPECT_TRUE(in.consume(short2_frame(1037, 100, 180)));
  EXPECT_EQ(in.counters().wrong_type, 2u);
}

TEST(CanPositionInput, UtcIsAcceptedAsTheSpecsChar4AsWellAsUchar4) {
  SimClock clock;
  CanPositionInput in(PositionFix{}, 2026.5, clock);
  CanFrame utc = utc_frame(13, 43, 22);
  utc.data[1] = can::data_type::kChar4;  // 13h43min22s as the spec's example: 13 43 22 00
  EXPECT_TRUE(in.consume(utc));
  EXPECT_EQ(in.counters().utc, 1u);
  utc.data[4] = 0xF3;  // -13 as CHAR: out of range, not 243
  EXPECT_TRUE(in.consume(utc));
  EXPECT_EQ(in.counters().out_of_range, 1u);
}

TEST(CanPositionInput, Short2HeightIsScaledLikeTheOtherAnalogValues) {
  SimClock clock;
  CanPositionInput in(configured_fix(), 2026.5, clock);
  EXPECT_TRUE(in.consume(short2_frame(1038, 3276, 10000)));  // 3276/32767 of 10 km
  EXPECT_EQ(in.counters().height, 1u);
  PositionFix fix;
  ASSERT_TRUE(in.latest(fix));
  EXPECT_NEAR(fix.alt_m, 3276.0 * 10000.0 / 32767.0, 1e-9);
}
