// can_airspeed_input: true-airspeed frames from the bus (CANaerospace 316, FLOAT m/s; CAN-FIX 397,
// UINT 0.1 kn) as the airspeed the AHRS removes a turn's centripetal acceleration with --
// decoding and refusals on the component, and through the production topology on a simulated
// gentle turn.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <string_view>

#include "components/can_airspeed_input/can_airspeed_input.hpp"
#include "interfaces/frames.hpp"
#include "libraries/can_frames/can_frames.hpp"
#include "platform/sim/sim_clock.hpp"
#include "tests/support/memory_can_port.hpp"
#include "tests/support/simulated_node.hpp"

using namespace strapdown;
using strapdown::testing::MemoryCanPort;

namespace {
constexpr double kM_sPerKnot = 1852.0 / 3600.0;

CanFrame tas_frame(float m_s, std::uint8_t type = can::data_type::kFloat, std::uint8_t service = 0) {
  const auto word = std::bit_cast<std::uint32_t>(m_s);
  CanFrame f;
  f.id = CanAirspeedInput::kCanaerospaceId;
  f.dlc = 8;
  f.data = {9, type, service, 0, static_cast<std::uint8_t>(word >> 24), static_cast<std::uint8_t>(word >> 16),
            static_cast<std::uint8_t>(word >> 8), static_cast<std::uint8_t>(word)};
  return f;
}
// CAN-FIX 397 (0x18D): node, index, status (bit 0 annunciate, 1 quality, 2 failure, 4-7 meta),
// UINT 0.1 kn little-endian.
CanFrame fix_tas_frame(double kt, std::uint8_t status = 0, std::uint8_t index = 0) {
  const auto raw = static_cast<std::uint16_t>(std::lround(kt * 10.0));
  CanFrame f;
  f.id = CanAirspeedInput::kCanfixId;
  f.dlc = 5;
  f.data = {0x30, index, status, static_cast<std::uint8_t>(raw & 0xFF), static_cast<std::uint8_t>(raw >> 8), 0, 0, 0};
  return f;
}
}  // namespace

TEST(CanAirspeedInput, AFloatFrameIsTheTrueAirspeedInMetresPerSecond) {
  SimClock clock;
  CanAirspeedInput in(clock);
  double tas = -1.0;
  EXPECT_FALSE(in.latest_m_s(tas)) << "nothing before the first frame";
  EXPECT_EQ(tas, -1.0);
  EXPECT_EQ(CanAirspeedInput::kCanaerospaceId, 316u);
  EXPECT_TRUE(in.consume(tas_frame(72.5f)));
  ASSERT_TRUE(in.latest_m_s(tas));
  EXPECT_DOUBLE_EQ(tas, 72.5);
  EXPECT_EQ(in.counters().accepted, 1u);
  EXPECT_EQ(in.rejected(), 0u);
}

TEST(CanAirspeedInput, OtherIdsAreLeftForTheNextConsumer) {
  SimClock clock;
  CanAirspeedInput in(clock);
  CanFrame f = tas_frame(50.0f);
  f.id = 315;  // indicated airspeed: not what the centripetal correction needs
  EXPECT_FALSE(in.consume(f));
  f.id = 1036;
  EXPECT_FALSE(in.consume(f));
  EXPECT_EQ(in.counters().accepted + in.rejected(), 0u);
}

TEST(CanAirspeedInput, BadFramesAreCountedByReasonAndChangeNothing) {
  SimClock clock;
  CanAirspeedInput in(clock);
  ASSERT_TRUE(in.consume(tas_frame(60.0f)));
  CanFrame short_frame = tas_frame(99.0f);
  short_frame.dlc = 6;
  EXPECT_TRUE(in.consume(short_frame));
  EXPECT_TRUE(in.consume(tas_frame(99.0f, can::data_type::kLong)));
  EXPECT_TRUE(in.consume(tas_frame(99.0f, can::data_type::kFloat, 3)));  // the sender: not good
  EXPECT_TRUE(in.consume(tas_frame(std::numeric_limits<float>::quiet_NaN())));
  EXPECT_TRUE(in.consume(tas_frame(-1.0f)));
  EXPECT_TRUE(in.consume(tas_frame(400.0f)));
  const CanAirspeedCounters& c = in.counters();
  EXPECT_EQ(c.wrong_length, 1u);
  EXPECT_EQ(c.wrong_type, 1u);
  EXPECT_EQ(c.not_good, 1u);
  EXPECT_EQ(c.out_of_range, 3u);
  EXPECT_EQ(in.rejected(), 6u);
  double tas = 0.0;
  ASSERT_TRUE(in.latest_m_s(tas));
  EXPECT_DOUBLE_EQ(tas, 60.0) << "the last good value stands";
}

TEST(CanAirspeedInput, AnAirspeedNotRefreshedForASecondIsGoneAndTheLossCountedOnce) {
  SimClock clock;
  CanAirspeedInput in(clock);
  ASSERT_TRUE(in.consume(tas_frame(60.0f)));
  double tas = 0.0;
  clock.advance_ns(from_seconds(0.9));
  EXPECT_TRUE(in.latest_m_s(tas));
  clock.advance_ns(from_seconds(0.2));
  EXPECT_FALSE(in.latest_m_s(tas));
  EXPECT_FALSE(in.latest_m_s(tas));
  EXPECT_EQ(in.counters().losses, 1u);
  ASSERT_TRUE(in.consume(tas_frame(61.0f)));
  EXPECT_TRUE(in.latest_m_s(tas));
  EXPECT_DOUBLE_EQ(tas, 61.0);
}

TEST(CanAirspeedInput, ACanfixFrameIsTheTrueAirspeedInTenthsOfAKnot) {
  SimClock clock;
  CanAirspeedInput in(clock, can::Profile::kCanfix);
  EXPECT_EQ(in.id(), 397u);
  EXPECT_EQ(CanAirspeedInput::kCanfixId, 0x18Du);
  CanFrame cas = tas_frame(50.0f);
  EXPECT_FALSE(in.consume(cas)) << "CANaerospace 316 is not CAN-FIX's";
  EXPECT_TRUE(in.consume(fix_tas_frame(140.0)));
  double tas = 0.0;
  ASSERT_TRUE(in.latest_m_s(tas));
  EXPECT_NEAR(tas, 140.0 * kM_sPerKnot, 1e-9);
  // The annunciate bit (an alarm limit passed, e.g. above Vne) is still a good value.
  EXPECT_TRUE(in.consume(fix_tas_frame(170.3, 0x01)));
  ASSERT_TRUE(in.latest_m_s(tas));
  EXPECT_NEAR(tas, 170.3 * kM_sPerKnot, 1e-9);
  EXPECT_EQ(in.counters().accepted, 2u);
  EXPECT_EQ(in.rejected(), 0u);
}

TEST(CanAirspeedInput, ACanfixFrameFlaggedBadOrNotTheValueChangesNothing) {
  SimClock clock;
  CanAirspeedInput in(clock, can::Profile::kCanfix);
  ASSERT_TRUE(in.consume(fix_tas_frame(100.0)));
  CanFrame short_frame = fix_tas_frame(120.0);
  short_frame.dlc = 4;
  EXPECT_TRUE(in.consume(short_frame));
  EXPECT_TRUE(in.consume(fix_tas_frame(120.0, 0x02)));     // quality: the sender does not trust it
  EXPECT_TRUE(in.consume(fix_tas_frame(120.0, 0x04)));     // failure: known bad
  EXPECT_TRUE(in.consume(fix_tas_frame(120.0, 0x00, 1)));  // TAS has one index
  EXPECT_TRUE(in.consume(fix_tas_frame(120.0, 0x20)));     // meta 2: the parameter's Max
  EXPECT_TRUE(in.consume(fix_tas_frame(999.9)));           // within the spec, above 350 m/s
  const CanAirspeedCounters& c = in.counters();
  EXPECT_EQ(c.wrong_length, 1u);
  EXPECT_EQ(c.not_good, 2u);
  EXPECT_EQ(c.wrong_index, 1u);
  EXPECT_EQ(c.wrong_type, 0u);
  EXPECT_EQ(c.meta, 1u);
  EXPECT_EQ(c.out_of_range, 1u);
  EXPECT_EQ(in.rejected(), 5u) << "a meta value is not an error";
  double tas = 0.0;
  ASSERT_TRUE(in.latest_m_s(tas));
  EXPECT_NEAR(tas, 100.0 * kM_sPerKnot, 1e-9) << "the last good value stands";
}

// The spec asks airspeed at least twice a second: a 2 Hz sender that misses one frame keeps it.
TEST(CanAirspeedInput, ACanfixAirspeedIsFreshForThreeOfTheSpecsSlowestPeriods) {
  SimClock clock;
  CanAirspeedInput in(clock, can::Profile::kCanfix);
  ASSERT_TRUE(in.consume(fix_tas_frame(90.0)));
  double tas = 0.0;
  clock.advance_ns(from_seconds(1.4));
  EXPECT_TRUE(in.latest_m_s(tas));
  clock.advance_ns(from_seconds(0.2));
  EXPECT_FALSE(in.latest_m_s(tas));
  EXPECT_EQ(in.counters().losses, 1u);
}

// The wiring: with either profile the topology listens for the profile's TAS (CANaerospace 316,
// CAN-FIX 397) and hands it to the AHRS. A 0.5 deg/s turn at 140 kt (bank 3.7 deg) for two
// minutes: with the bus's airspeed the bank holds (measured 0.07 deg); when the frames stop the
// loss is counted and the AHRS goes on without it.
namespace {
void gentle_turn_with_the_bus_airspeed(const char* profile, CanFrame (*tas_at_kt)(double), double period_s) {
  NodeConfig config;
  config.gyro.present = true;
  config.can.profile = profile;
  sim::ProfileOptions p;
  p.kind = sim::ProfileKind::kTurn;
  p.speed_kt = 140.0;
  p.turn_rate_deg_s = 0.5;
  p.straight_s = 40.0;
  p.turn_s = 120.0;
  p.roll_rate_deg_s = 5.0;
  SimClock clock;
  MemoryCanPort can(&clock);
  strapdown::testing::SimulatedNodeOptions o;
  o.flight = p;
  o.schedule = &clock;
  o.wall_clock_timer = false;
  o.can.port = &can;
  strapdown::testing::SimulatedNode n(config, o);
  ASSERT_NE(n.node.can_airspeed(), nullptr);
  const std::uint32_t tas_id = tas_at_kt(0.0).id;
  EXPECT_EQ(n.node.can_airspeed()->id(), tas_id);
  const std::span<const std::uint32_t> ids = NodeTopology::can_receive_ids(config, o.can);
  EXPECT_NE(std::find(ids.begin(), ids.end(), tas_id), ids.end()) << "the receive filter passes " << tas_id;
  if (std::string_view(profile) == "canfix") {
    // ... and still every node-specific channel, 1761-2015 (the node services' requests).
    EXPECT_EQ(ids.size(), 256u);
    for (std::uint32_t id = 1761; id <= 2015; ++id) EXPECT_NE(std::find(ids.begin(), ids.end(), id), ids.end()) << id;
  }

  struct Sink final : SolutionSinkPort {
    void publish(const AttitudeSolution& s, const NodeStatus&) override { latest = s; }
    AttitudeSolution latest;
  } sink;
  n.node.add_sink(sink, 1);
  const sim::TurnTimeline tl = *n.trajectory.turn_timeline();
  const double end_s = tl.roll_out_end_s + 30.0;
  const auto frames = static_cast<std::uint64_t>(end_s * config.frame.rate_Hz);
  const auto every = static_cast<std::uint64_t>(std::llround(period_s * config.frame.rate_Hz));
  double worst_attitude_deg = 0.0;
  long valid = 0, samples = 0;
  for (std::uint64_t i = 0; i < frames; ++i) {
    const TimeNs t_ns = static_cast<TimeNs>(std::llround(static_cast<double>(i) * 1e9 / config.frame.rate_Hz));
    clock.set_ns(t_ns);
    if (i % every == 0) can.inbox.push_back(tas_at_kt(p.speed_kt));
    n.node.executive().run_frame(t_ns);
    const double t_s = to_seconds(sink.latest.time_ns);
    if (t_s < 20.0) continue;
    const sim::VehicleState truth = n.trajectory.at(t_s);
    ++samples;
    if (!sink.latest.attitude_valid) continue;
    ++valid;
    worst_attitude_deg = std::max({worst_attitude_deg, std::abs(wrap_180(sink.latest.roll_deg - truth.roll_deg)),
                                   std::abs(sink.latest.pitch_deg - truth.pitch_deg)});
  }
  const NodeCounters c = n.node.counters();
  std::printf("%s bus airspeed: %u frames, worst attitude %.3f deg, valid %ld of %ld\n", profile,
              c.can_airspeed.accepted, worst_attitude_deg, valid, samples);
  EXPECT_GE(c.can_airspeed.accepted, static_cast<std::uint32_t>(frames / every));
  EXPECT_EQ(c.can_airspeed.losses, 0u);
  EXPECT_EQ(valid, samples);
  EXPECT_LE(worst_attitude_deg, 1.0) << "without an airspeed this turn is 4.5 deg off (ahrs_test)";

  for (std::uint64_t i = frames; i < frames + 200; ++i) {  // the air data computer falls silent
    const TimeNs t_ns = static_cast<TimeNs>(std::llround(static_cast<double>(i) * 1e9 / config.frame.rate_Hz));
    clock.set_ns(t_ns);
    n.node.executive().run_frame(t_ns);
  }
  EXPECT_EQ(n.node.counters().can_airspeed.losses, 1u);
}
}  // namespace

TEST(CanAirspeedInput, TheBusAirspeedReachesTheAhrsThroughTheTopologyAndKeepsAGentleTurnsBank) {
  gentle_turn_with_the_bus_airspeed(
      "canaerospace", [](double kt) { return tas_frame(static_cast<float>(kt * kM_sPerKnot)); }, 0.1);
}

// CAN-FIX at the spec's slowest airspeed rate, twice a second.
TEST(CanAirspeedInput, TheCanfixAirspeedReachesTheAhrsThroughTheTopologyAndKeepsAGentleTurnsBank) {
  gentle_turn_with_the_bus_airspeed("canfix", [](double kt) { return fix_tas_frame(kt); }, 0.5);
}

// `strapdown run` on simulated or recorded sensors: a TAS on the bus belongs to another flight
// than the one the sensors describe. It is consumed and counted, and the AHRS does not take it.
TEST(CanAirspeedInput, WithSimulatedSensorsTheBusAirspeedIsCountedButNotGivenToTheAhrs) {
  NodeConfig config;
  config.gyro.present = true;
  config.can.profile = "canaerospace";
  SimClock clock;
  MemoryCanPort can(&clock);
  strapdown::testing::SimulatedNodeOptions o;
  o.flight.kind = sim::ProfileKind::kTurn;  // 100 kt, standard rate
  o.schedule = &clock;
  o.wall_clock_timer = false;
  o.can.port = &can;
  o.can.airspeed_to_ahrs = false;
  strapdown::testing::SimulatedNode n(config, o);
  EXPECT_FALSE(n.node.can_airspeed_feeds_ahrs());
  struct Sink final : SolutionSinkPort {
    void publish(const AttitudeSolution& s, const NodeStatus&) override { latest = s; }
    AttitudeSolution latest;
  } sink;
  n.node.add_sink(sink, 1);
  double worst_attitude_deg = 0.0;
  for (std::uint64_t i = 0; i < 100 * 120; ++i) {
    const TimeNs t_ns = static_cast<TimeNs>(i) * 10'000'000;
    clock.set_ns(t_ns);
    // A foreign air data computer says 200 kt: taken, this turn's bank would be 11 deg wrong.
    if (i % 10 == 0) can.inbox.push_back(tas_frame(static_cast<float>(200.0 * kM_sPerKnot)));
    n.node.executive().run_frame(t_ns);
    const double t_s = to_seconds(sink.latest.time_ns);
    if (t_s < 20.0 || !sink.latest.attitude_valid) continue;
    const sim::VehicleState truth = n.trajectory.at(t_s);
    worst_attitude_deg = std::max(worst_attitude_deg, std::abs(wrap_180(sink.latest.roll_deg - truth.roll_deg)));
  }
  EXPECT_GE(n.node.counters().can_airspeed.accepted, 1000u);
  EXPECT_LE(worst_attitude_deg, 1.0);
}
