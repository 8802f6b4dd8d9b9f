// can_publisher: every DBC frame at its own interval, message codes per ID without gaps and
// wrapping, data status from the flags, TIS interval changes, drops counted, values placed.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <map>
#include <vector>

#include "components/can_publisher/can_publisher.hpp"
#include "platform/sim/sim_clock.hpp"
#include "tests/support/memory_can_port.hpp"

using namespace strapdown;
using strapdown::testing::MemoryCanPort;

namespace {

constexpr TimeNs kTick = 10 * kNsPerMs;

AttitudeSolution good_solution() {
  AttitudeSolution s;
  s.heading_mag_deg = 200.0;
  s.heading_true_deg = 203.0;
  s.declination_deg = 3.0;
  s.pitch_deg = 5.5;
  s.roll_deg = -10.25;
  s.heading_rate_deg_s = 1.0;
  s.acc_g = {0.1, -0.2, -0.97};
  s.gyro_present = true;
  s.gyro_dps = {2.5, -1.25, 3.0};
  s.gyro_bias_dps = {0.5, 0.25, -0.5};
  s.attitude_valid = s.heading_valid = s.heading_true_valid = true;
  return s;
}

struct Bench {
  explicit Bench(can::Profile p = can::Profile::kCanaerospace, std::uint8_t node = 1, TimeNs tick_ns = kTick,
                 bool gyro = true)
      : tick(tick_ns), port(&clock), publisher(p, node, port, clock, tick_ns, gyro) {}
  void run_for(double seconds, const AttitudeSolution& s = good_solution()) {
    const auto ticks = static_cast<int>(seconds * 1e9 / static_cast<double>(tick));
    for (int i = 0; i < ticks; ++i) {
      publisher.publish(s, status);
      clock.advance_ns(tick);
    }
  }
  TimeNs tick;
  SimClock clock;
  MemoryCanPort port;
  CanPublisher publisher;
  NodeStatus status;
};

float be_float(const CanFrame& f) {
  return std::bit_cast<float>(static_cast<std::uint32_t>((f.data[4] << 24) | (f.data[5] << 16) | (f.data[6] << 8) | f.data[7]));
}
std::int16_t le16(const CanFrame& f) { return static_cast<std::int16_t>(f.data[3] | (f.data[4] << 8)); }

}  // namespace

TEST(CanPublisher, SendsEveryPeriodicDbcFrameAtItsCycleTime) {
  for (can::Profile p : {can::Profile::kCanaerospace, can::Profile::kCanfix}) {
    Bench b(p);
    b.run_for(10.0);
    for (const can::MessageSpec& m : can::profile_messages(p)) {
      if (m.cycle_ms == 0) continue;
      // CAN-FIX node status (issue 11): one parameter per message, so each status type is a
      // stream of its own on the node-specific ID, at the message's cycle, DLC 3 + its size.
      const bool canfix_status = p == can::Profile::kCanfix && m.id == can::fix::NodeSpecific::kFrameId;
      for (int type : canfix_status ? std::vector<int>{0, 5, 6, 7, 256} : std::vector<int>{-1}) {
        std::vector<CanFrame> frames;
        for (const CanFrame& f : b.port.sent_with_id(m.id)) {
          if (type < 0 || (f.data[1] | (f.data[2] << 8)) == type) frames.push_back(f);
        }
        EXPECT_NEAR(static_cast<double>(frames.size()), 10000.0 / m.cycle_ms, 1.0) << m.name << " " << type;
        for (std::size_t i = 1; i < frames.size(); ++i) {
          EXPECT_EQ(frames[i].timestamp_ns - frames[i - 1].timestamp_ns, static_cast<TimeNs>(m.cycle_ms) * kNsPerMs) << m.name;
        }
        const int dlc = type < 0 ? m.dlc : type == 0 ? 5 : 7;
        for (const CanFrame& f : frames) EXPECT_EQ(f.dlc, dlc) << m.name << " " << type;
      }
    }
  }
}

// The start-up bus-load check of `strapdown run` (can.max_bus_share_pct) rests on this figure:
// it must be what the publisher really sends, frame by frame, DLC by DLC.
TEST(CanPublisher, ItsBusLoadFigureIsTheBitsItReallySendsAtEveryFrameRate) {
  for (bool gyro : {false, true})
  for (can::Profile p : {can::Profile::kCanaerospace, can::Profile::kCanfix}) {
    for (double rate_Hz : {100.0, 1000.0, 40.0, 10.0}) {  // 40 and 10 Hz: slower than the 20 ms IDs
      const auto tick = static_cast<TimeNs>(1e9 / rate_Hz);
      Bench b(p, 7, tick, gyro);
      b.run_for(20.0);
      double nominal = 0.0, worst = 0.0;
      for (const CanFrame& f : b.port.sent) {
        nominal += can::frame_bits_nominal(f.dlc);
        worst += can::frame_bits_worst(f.dlc);
      }
      const can::BusLoad load = published_bus_load(p, tick, gyro);
      const std::string where = std::string(can::profile_name(p)) + " at " + std::to_string(rate_Hz) + " Hz" +
                                (gyro ? " with a gyro" : "");
      // Within the one frame per ID that a 20 s window may gain or miss at its ends.
      EXPECT_NEAR(static_cast<double>(b.port.sent.size()) / 20.0, load.frames_per_s, 12.0 / 20.0) << where;
      EXPECT_NEAR(nominal / 20.0, load.bits_per_s_nominal, 12.0 * 111 / 20.0) << where;
      EXPECT_NEAR(worst / 20.0, load.bits_per_s_worst, 12.0 * 135 / 20.0) << where;
    }
  }
  // The default sets (docs/can.md): CANaerospace 5 IDs at 50 Hz, 3 at 20, 1133 at 10, 1121 at 1,
  // three status IDs at 2, all DLC 8; CAN-FIX 7 parameters at 20 Hz (DLC 5) and 7 status types at
  // 1 Hz (one DLC 5, six DLC 7).
  const can::BusLoad cas = published_bus_load(can::Profile::kCanaerospace, kTick);
  EXPECT_DOUBLE_EQ(cas.frames_per_s, 327.0);
  EXPECT_DOUBLE_EQ(cas.bits_per_s_nominal, 327.0 * 111);
  EXPECT_DOUBLE_EQ(cas.bits_per_s_worst, 327.0 * 135);
  const can::BusLoad fix = published_bus_load(can::Profile::kCanfix, kTick);
  EXPECT_DOUBLE_EQ(fix.frames_per_s, 147.0);
  EXPECT_DOUBLE_EQ(fix.bits_per_s_nominal, 141.0 * 87 + 6.0 * 103);
  // A gyro adds the body rates: CANaerospace 303-305 at 50 Hz, CAN-FIX 1024-1026 at 20 Hz.
  EXPECT_DOUBLE_EQ(published_bus_load(can::Profile::kCanaerospace, kTick, true).frames_per_s, 327.0 + 150.0);
  EXPECT_DOUBLE_EQ(published_bus_load(can::Profile::kCanfix, kTick, true).frames_per_s, 147.0 + 60.0);
  // At 10 Hz every 20 and 50 ms ID goes out once a frame.
  EXPECT_DOUBLE_EQ(published_bus_load(can::Profile::kCanaerospace, 100 * kNsPerMs).frames_per_s, 8 * 10 + 10 + 1 + 3 * 2);
}

TEST(CanPublisher, AnIntervalThatIsNoMultipleOfTheFramePeriodAveragesRight) {
  Bench b;
  ASSERT_TRUE(b.publisher.set_interval_ms(311, 25));
  b.run_for(10.0);
  EXPECT_NEAR(static_cast<double>(b.port.sent_with_id(311).size()), 400.0, 1.0);
}

TEST(CanPublisher, StaggersTheIdsSoNoFrameComesNearATenFrameTxQueue) {
  Bench b;
  b.run_for(10.0);
  std::map<TimeNs, int> per_tick;
  for (const CanFrame& f : b.port.sent) ++per_tick[f.timestamp_ns];
  int most = 0;
  for (const auto& [t, n] : per_tick) most = std::max(most, n);
  std::printf("most frames in one 10 ms tick: %d of %zu IDs\n", most, b.publisher.message_count());
  EXPECT_LE(most, 6);  // all 12 IDs at once without the stagger
}

TEST(CanPublisher, MessageCodesCountPerIdWithoutGapsAndWrapAt255) {
  Bench b;
  b.run_for(12.0);  // 600 frames of the 50 Hz IDs: wraps twice
  const auto pitch = b.port.sent_with_id(311);
  ASSERT_GT(pitch.size(), 512u);
  for (std::size_t i = 0; i < pitch.size(); ++i) EXPECT_EQ(pitch[i].data[3], i % 256) << i;
  const auto heading = b.port.sent_with_id(321);
  for (std::size_t i = 0; i < heading.size(); ++i) EXPECT_EQ(heading[i].data[3], i % 256) << i;
}

TEST(CanPublisher, ADroppedFrameIsCountedAndLeavesAGapInItsMessageCode) {
  Bench b;
  b.run_for(0.2);
  b.port.fail_next(1000, CanSendResult::kDroppedFull);
  b.run_for(0.1);
  b.port.fail_next(0, CanSendResult::kOk);
  b.run_for(0.2);
  EXPECT_GT(b.publisher.counters().dropped_count, 0u);
  const auto pitch = b.port.sent_with_id(311);
  bool gap = false;
  for (std::size_t i = 1; i < pitch.size(); ++i) gap |= pitch[i].data[3] != static_cast<std::uint8_t>(pitch[i - 1].data[3] + 1);
  EXPECT_TRUE(gap);
  // The counters frame reports the drops.
  b.run_for(0.6);
  const auto counters = b.port.sent_with_id(1801);
  ASSERT_FALSE(counters.empty());
  EXPECT_EQ(counters.back().data[4], b.publisher.counters().dropped_count & 0xFF);
}

TEST(CanPublisher, PlacesTheValuesWithTheBusSigns) {
  Bench b;
  b.run_for(1.0);
  EXPECT_FLOAT_EQ(be_float(b.port.sent_with_id(311).back()), 5.5f);
  EXPECT_FLOAT_EQ(be_float(b.port.sent_with_id(312).back()), -10.25f);
  EXPECT_FLOAT_EQ(be_float(b.port.sent_with_id(321).back()), -160.0f);  // +-180 form of 200
  EXPECT_FLOAT_EQ(be_float(b.port.sent_with_id(1069).back()), 200.0f);
  EXPECT_FLOAT_EQ(be_float(b.port.sent_with_id(1133).back()), -157.0f);
  EXPECT_FLOAT_EQ(be_float(b.port.sent_with_id(1121).back()), 3.0f);
  EXPECT_FLOAT_EQ(be_float(b.port.sent_with_id(302).back()), 0.97f);  // normal acceleration up +
  EXPECT_FLOAT_EQ(be_float(b.port.sent_with_id(301).back()), -0.2f);
  for (const CanFrame& f : b.port.sent) EXPECT_EQ(f.data[0], 1);  // node ID

  Bench fix(can::Profile::kCanfix, 7);
  fix.run_for(1.0);
  EXPECT_EQ(le16(fix.port.sent_with_id(384).back()), 550);
  EXPECT_EQ(le16(fix.port.sent_with_id(385).back()), -1025);
  EXPECT_EQ(static_cast<std::uint16_t>(le16(fix.port.sent_with_id(389).back())), 2000);
  EXPECT_EQ(le16(fix.port.sent_with_id(394).back()), 970);
  EXPECT_EQ(fix.port.sent_with_id(384).back().data[0], 7);
  EXPECT_FALSE(fix.port.sent_with_id(1760 + 7).empty());  // node status at 1760 + node ID
  EXPECT_TRUE(fix.port.sent_with_id(1761).empty());
}

TEST(CanPublisher, ServiceCodesSayWhyTheDataIsInvalid) {
  AttitudeSolution s = good_solution();
  s.heading_valid = s.heading_true_valid = false;
  s.flags = flag::kTurnGate;
  Bench b;
  b.run_for(1.0, s);
  EXPECT_EQ(b.port.sent_with_id(321).back().data[2], static_cast<int>(DataStatus::kAccelOrTurn));
  EXPECT_EQ(b.port.sent_with_id(1069).back().data[2], static_cast<int>(DataStatus::kAccelOrTurn));
  EXPECT_EQ(b.port.sent_with_id(1133).back().data[2], static_cast<int>(DataStatus::kAccelOrTurn));
  EXPECT_EQ(b.port.sent_with_id(311).back().data[2], 0);  // attitude still good
  EXPECT_EQ(b.port.sent_with_id(312).back().data[2], 0);

  AttitudeSolution t = good_solution();
  t.heading_true_valid = false;
  t.flags = flag::kNoPosition;
  EXPECT_EQ(true_heading_status(t), DataStatus::kNoPosition);
  EXPECT_EQ(heading_status(t), DataStatus::kGood);
  EXPECT_EQ(variation_status(t), DataStatus::kNoPosition);

  AttitudeSolution f = good_solution();
  f.attitude_valid = f.heading_valid = f.heading_true_valid = false;
  f.flags = flag::kAccStuck;
  EXPECT_EQ(attitude_status(f), DataStatus::kSensorFault);
  EXPECT_EQ(heading_status(f), DataStatus::kSensorFault);
  f.flags = flag::kNoSample;
  EXPECT_EQ(attitude_status(f), DataStatus::kNoSample);
  AttitudeSolution h = good_solution();
  h.heading_valid = false;
  for (auto [bit, want] : {std::pair{flag::kPitchLimit, DataStatus::kPitchLimit}, {flag::kBlackout, DataStatus::kBlackout},
                           {flag::kMagDisturbance, DataStatus::kMagDisturbance}, {flag::kHoldOff, DataStatus::kAccelOrTurn},
                           {flag::kAccelGate, DataStatus::kAccelOrTurn}, {flag::kMagStuck, DataStatus::kSensorFault}}) {
    h.flags = bit;
    EXPECT_EQ(heading_status(h), want) << bit;
  }
}

TEST(CanPublisher, CanfixQualityAndFailureBitsFollowTheFlags) {
  AttitudeSolution s = good_solution();
  s.heading_valid = false;
  s.flags = flag::kAccelGate;
  Bench b(can::Profile::kCanfix);
  b.run_for(0.5, s);
  EXPECT_EQ(b.port.sent_with_id(389).back().data[2], 0x02);  // quality: may be bad
  EXPECT_EQ(b.port.sent_with_id(384).back().data[2], 0x00);
  s.attitude_valid = false;
  s.flags = flag::kAccSaturated;
  b.run_for(0.5, s);
  EXPECT_EQ(b.port.sent_with_id(389).back().data[2], 0x04);  // failure: known bad
  EXPECT_EQ(b.port.sent_with_id(384).back().data[2], 0x04);
}

TEST(CanPublisher, StatusFramesCarryTheFlagWordAndValidity) {
  AttitudeSolution s = good_solution();
  s.flags = flag::kUncalibrated | flag::kNoPosition | flag::kCaution;
  s.heading_true_valid = false;
  Bench b;
  b.status.overrun = true;
  b.run_for(1.0, s);
  const CanFrame flags = b.port.sent_with_id(1800).back();
  EXPECT_EQ(flags.data[1], can::data_type::kUlong);
  const std::uint32_t word = (std::uint32_t{flags.data[4]} << 24) | (flags.data[5] << 16) | (flags.data[6] << 8) | flags.data[7];
  EXPECT_EQ(word, s.flags);
  const CanFrame counters = b.port.sent_with_id(1801).back();
  EXPECT_EQ(counters.data[7], 0b0'1101);  // overrun, heading valid, attitude valid; no true heading
}

TEST(CanPublisher, ANonFiniteValueIsNeverSentAsGood) {
  AttitudeSolution s = good_solution();
  s.pitch_deg = std::nan("");
  Bench b;
  b.run_for(0.2, s);
  EXPECT_EQ(b.port.sent_with_id(311).back().data[2], static_cast<int>(DataStatus::kInvalid));
}

TEST(CanPublisher, TisChangesOneIdsIntervalAndRejectsUnknownIdsAndBadIntervals) {
  Bench b;
  EXPECT_TRUE(b.publisher.set_interval_ms(1133, 200));
  EXPECT_EQ(b.publisher.interval_ms(1133), 200u);
  EXPECT_FALSE(b.publisher.set_interval_ms(999, 100));
  EXPECT_FALSE(b.publisher.set_interval_ms(311, 5));  // faster than the frame rate
  EXPECT_FALSE(b.publisher.set_interval_ms(311, 0));
  EXPECT_FALSE(b.publisher.set_interval_ms(311, -20));
  EXPECT_EQ(b.publisher.interval_ms(311), 20u);
  b.run_for(10.0);
  EXPECT_NEAR(static_cast<double>(b.port.sent_with_id(1133).size()), 50.0, 1.0);
  EXPECT_NEAR(static_cast<double>(b.port.sent_with_id(311).size()), 500.0, 1.0);
}

TEST(CanPublisher, AStallReanchorsInsteadOfSendingABurst) {
  Bench b;
  b.run_for(1.0);
  const std::size_t before = b.port.sent_with_id(311).size();
  b.clock.advance_ns(2 * kNsPerSecond);
  b.publisher.publish(good_solution(), b.status);
  EXPECT_EQ(b.port.sent_with_id(311).size(), before + 1);
}

// Issue 10: in a compass-only turn the accelerometer reads wings level, so pitch and roll are
// sent as doubtful (CANaerospace service code accel_or_turn on 311/312, CAN-FIX quality bit on
// PITCH/ROLL) -- never as good -- while the body accelerations, which are measured right, stay good.
TEST(CanPublisher, CompassOnlyAttitudeInATurnIsSentDoubtfulAndTheAccelerationsStayGood) {
  AttitudeSolution s = good_solution();
  s.attitude_valid = s.heading_valid = false;
  s.flags = flag::kTurnGate;
  EXPECT_EQ(attitude_status(s), DataStatus::kAccelOrTurn);
  EXPECT_EQ(acceleration_status(s), DataStatus::kGood);
  s.flags = flag::kHoldOff;  // the hold after the roll-out
  EXPECT_EQ(attitude_status(s), DataStatus::kAccelOrTurn);
  Bench canaerospace(can::Profile::kCanaerospace);
  s.flags = flag::kTurnGate;
  canaerospace.run_for(0.5, s);
  for (std::uint32_t id : {311u, 312u}) {
    ASSERT_FALSE(canaerospace.port.sent_with_id(id).empty()) << id;
    EXPECT_EQ(canaerospace.port.sent_with_id(id).back().data[2], static_cast<std::uint8_t>(DataStatus::kAccelOrTurn)) << id;
  }
  Bench canfix(can::Profile::kCanfix);
  canfix.run_for(0.5, s);
  EXPECT_EQ(canfix.port.sent_with_id(384).back().data[2], 0x02);  // PITCH: quality, may be bad
  EXPECT_EQ(canfix.port.sent_with_id(385).back().data[2], 0x02);  // ROLL
}

// ---- issue 11: CAN-FIX conformance ------------------------------------------------------------

namespace {
std::vector<CanFrame> status_of_type(const MemoryCanPort& port, int type) {
  std::vector<CanFrame> out;
  for (const CanFrame& f : port.sent_with_id(1761)) {
    if (f.data[0] == 6 && (f.data[1] | (f.data[2] << 8)) == type) out.push_back(f);
  }
  return out;
}
}  // namespace

TEST(CanPublisher, CanfixNodeStatusIsOneParameterPerMessageWithItsTypeInBytesOneAndTwo) {
  AttitudeSolution s = good_solution();
  s.flags = flag::kMagStuck | flag::kNoSample | flag::kUncalibrated | flag::kTurnGate | flag::kCaution;
  Bench b(can::Profile::kCanfix);
  b.status.overrun = true;
  b.port.fail_next(2, CanSendResult::kDroppedFull);
  b.run_for(1.5, s);
  const auto word = status_of_type(b.port, 0);
  ASSERT_FALSE(word.empty());
  EXPECT_EQ(word.back().dlc, 5);  // 3 + WORD: what python-canfix's NodeStatus expects
  // Bits 0-12 as flags.hpp (stuck 2, no sample 12), 13 uncalibrated, 14 timing, 15 heading
  // condition (turn); caution is advisory and not an error bit.
  EXPECT_EQ(word.back().data[3] | (word.back().data[4] << 8), (1 << 2) | (1 << 12) | (1 << 13) | (1 << 14) | (1 << 15));
  const auto tx = status_of_type(b.port, 5);
  ASSERT_FALSE(tx.empty());
  EXPECT_EQ(tx.back().dlc, 7);  // 3 + UDINT
  EXPECT_EQ(tx.back().data[3] | (tx.back().data[4] << 8) | (tx.back().data[5] << 16) | (tx.back().data[6] << 24), 2);
  EXPECT_FALSE(status_of_type(b.port, 6).empty());
  EXPECT_FALSE(status_of_type(b.port, 7).empty());
  // Type 256 (device defined): the whole flag word, caution included.
  const auto flags = status_of_type(b.port, 256);
  ASSERT_FALSE(flags.empty());
  EXPECT_EQ(flags.back().dlc, 7);
  const std::uint32_t flag_word = flags.back().data[3] | (flags.back().data[4] << 8) | (flags.back().data[5] << 16) |
                             (static_cast<std::uint32_t>(flags.back().data[6]) << 24);
  EXPECT_EQ(flag_word, s.flags);
}

// Issue 14 item 7: a stall is silence on the bus; the status frames say how often and how long.
TEST(CanPublisher, OutagesGoOutInTheStatusFramesOfBothProfiles) {
  Bench canaerospace(can::Profile::kCanaerospace);
  canaerospace.status.outage_count = 70000;            // wraps in the 16-bit field: 70000 - 65536
  canaerospace.status.longest_outage_ns = 3014 * kNsPerMs + 700000;  // 3014.7 ms: whole ms sent
  canaerospace.run_for(1.0);
  const auto outages = canaerospace.port.sent_with_id(1802);
  ASSERT_GE(outages.size(), 2u) << "1802 goes out at 2 Hz";
  const CanFrame& f = outages.back();
  EXPECT_EQ(f.dlc, 8);
  EXPECT_EQ(f.data[1], can::data_type::kUshort2);
  EXPECT_EQ(f.data[1], 13) << "USHORT2 is CANaerospace data type 13";
  EXPECT_EQ((f.data[4] << 8) | f.data[5], 70000 - 65536);
  EXPECT_EQ((f.data[6] << 8) | f.data[7], 3014);
  canaerospace.status.longest_outage_ns = 100 * kNsPerSecond;  // longer than 65.535 s: saturates
  canaerospace.run_for(1.0);
  const CanFrame g = canaerospace.port.sent_with_id(1802).back();  // a copy: the vector is a temporary
  EXPECT_EQ((g.data[6] << 8) | g.data[7], 0xFFFF);

  Bench canfix(can::Profile::kCanfix);
  canfix.status.outage_count = 70000;
  canfix.status.longest_outage_ns = 3014 * kNsPerMs;
  canfix.run_for(1.5);
  const auto udint = [](const CanFrame& c) {
    return c.data[3] | (c.data[4] << 8) | (c.data[5] << 16) | (static_cast<std::uint32_t>(c.data[6]) << 24);
  };
  const auto count = status_of_type(canfix.port, 257);
  const auto longest = status_of_type(canfix.port, 258);
  ASSERT_FALSE(count.empty());
  ASSERT_FALSE(longest.empty());
  EXPECT_EQ(count.back().dlc, 7);
  EXPECT_EQ(udint(count.back()), 70000u);
  EXPECT_EQ(longest.back().dlc, 7);
  EXPECT_EQ(udint(longest.back()), 3014u);
}

TEST(CanPublisher, NoOutageReadsZeroInTheStatusFrames) {
  Bench canaerospace(can::Profile::kCanaerospace);
  canaerospace.run_for(1.0);
  const auto outages = canaerospace.port.sent_with_id(1802);
  ASSERT_FALSE(outages.empty());
  for (int i = 4; i < 8; ++i) EXPECT_EQ(outages.back().data[i], 0) << i;
}

TEST(CanPublisher, ACanfixStatusWordOfZeroMeansGood) {
  Bench b(can::Profile::kCanfix);
  b.run_for(1.5);
  const auto word = status_of_type(b.port, 0);
  ASSERT_FALSE(word.empty());
  EXPECT_EQ(word.back().data[3], 0);
  EXPECT_EQ(word.back().data[4], 0);
}

TEST(CanPublisher, EveryCanfixParameterGoesOutThreeTimesWithinTheShortestConsumerTimeout) {
  // FIX-Gateway's database marks PITCH, ROLL, ROT, ANORM, ALAT, ALONG old after 300 ms (tol).
  constexpr TimeNs kShortestTimeoutNs = 300 * kNsPerMs;
  Bench b(can::Profile::kCanfix);
  b.run_for(10.0);
  for (const PublishedFrame& f : published_frames(can::Profile::kCanfix)) {
    if (f.value == nullptr) continue;  // node status: not a parameter
    EXPECT_LE(3 * static_cast<TimeNs>(f.message->cycle_ms) * kNsPerMs, kShortestTimeoutNs) << f.message->name;
    const auto frames = b.port.sent_with_id(f.message->id);
    ASSERT_GT(frames.size(), 100u) << f.message->name;
    TimeNs worst_ns = 0;
    for (std::size_t i = 1; i < frames.size(); ++i) {
      worst_ns = std::max(worst_ns, frames[i].timestamp_ns - frames[i - 1].timestamp_ns);
    }
    EXPECT_LE(3 * worst_ns, kShortestTimeoutNs) << f.message->name;
  }
}

TEST(CanPublisher, ADisabledCanfixParameterIsNotSentUntilEnabledAgain) {
  Bench b(can::Profile::kCanfix);
  EXPECT_TRUE(b.publisher.set_parameter_enabled(389, false));
  b.run_for(1.0);
  EXPECT_TRUE(b.port.sent_with_id(389).empty());
  EXPECT_FALSE(b.port.sent_with_id(384).empty());
  EXPECT_TRUE(b.publisher.set_parameter_enabled(389, true));
  b.run_for(1.0);
  EXPECT_NEAR(static_cast<double>(b.port.sent_with_id(389).size()), 20.0, 1.0);
}

TEST(CanPublisher, OnlyOurOwnParametersCanBeDisabled) {
  Bench b(can::Profile::kCanfix);
  EXPECT_FALSE(b.publisher.set_parameter_enabled(387, false));   // indicated airspeed: not ours
  EXPECT_FALSE(b.publisher.set_parameter_enabled(1761, false));  // node status is no parameter
  EXPECT_TRUE(b.publisher.parameter_enabled(384));
}

TEST(CanPublisher, ANodeReportSendsEveryEnabledParameterAtTheNextPublish) {
  Bench b(can::Profile::kCanfix);
  b.publisher.set_parameter_enabled(396, false);
  b.run_for(1.0);
  const std::size_t before = b.port.sent.size();
  b.publisher.report_all();
  b.publisher.publish(good_solution(), b.status);
  std::vector<std::uint32_t> ids;
  for (std::size_t i = before; i < b.port.sent.size(); ++i) ids.push_back(b.port.sent[i].id);
  for (std::uint32_t id : {384u, 385u, 389u, 394u, 395u, 1027u}) {
    EXPECT_NE(std::find(ids.begin(), ids.end(), id), ids.end()) << id;
  }
  EXPECT_EQ(std::find(ids.begin(), ids.end(), 396u), ids.end()) << "disabled: not even in a report";
}

// Issue 11 items 5 and 9: with a gyro the body rates go out, bias-corrected, FRD signs (p right
// wing down +, q nose up +, r nose right +), good in turns; without one, no rate frame at all.
TEST(CanPublisher, BodyRatesGoOutBiasCorrectedOnlyWhenAGyroIsFitted) {
  AttitudeSolution s = good_solution();
  s.flags = flag::kTurnGate;  // a turn: heading and compass attitude doubtful, rates still good
  Bench cas(can::Profile::kCanaerospace);
  cas.run_for(1.0, s);
  const std::array<std::pair<std::uint32_t, double>, 3> cas_rates{{{303, -1.5}, {304, 2.0}, {305, 3.5}}};
  for (const auto& [id, rate_dps] : cas_rates) {
    const auto frames = cas.port.sent_with_id(id);
    ASSERT_NEAR(static_cast<double>(frames.size()), 50.0, 1.0) << id;  // 20 ms
    EXPECT_FLOAT_EQ(be_float(frames.back()), static_cast<float>(rate_dps)) << id;
    EXPECT_EQ(frames.back().data[2], static_cast<std::uint8_t>(DataStatus::kGood)) << id;
  }
  Bench fix(can::Profile::kCanfix);
  fix.run_for(1.0, s);
  const std::array<std::pair<std::uint32_t, int>, 3> fix_rates{{{1024, -15}, {1025, 20}, {1026, 35}}};
  for (const auto& [id, tenths] : fix_rates) {
    const auto frames = fix.port.sent_with_id(id);
    ASSERT_NEAR(static_cast<double>(frames.size()), 20.0, 1.0) << id;  // 50 ms
    EXPECT_EQ(le16(frames.back()), tenths) << id;
    EXPECT_EQ(frames.back().data[2], 0) << id;  // no quality or failure bit
  }
  for (can::Profile p : {can::Profile::kCanaerospace, can::Profile::kCanfix}) {
    Bench none(p, 1, kTick, false);
    none.run_for(1.0);
    for (std::uint32_t id : {303u, 304u, 305u, 1024u, 1025u, 1026u}) EXPECT_TRUE(none.port.sent_with_id(id).empty()) << id;
    EXPECT_FALSE(none.port.sent_with_id(p == can::Profile::kCanfix ? 384u : 311u).empty());
  }
}

TEST(CanPublisher, AFaultyGyroSendsItsRatesAsSensorFault) {
  AttitudeSolution s = good_solution();
  s.flags = flag::kGyroStuck;
  Bench cas(can::Profile::kCanaerospace);
  cas.run_for(0.5, s);
  EXPECT_EQ(cas.port.sent_with_id(305).back().data[2], static_cast<std::uint8_t>(DataStatus::kSensorFault));
  Bench fix(can::Profile::kCanfix);
  fix.run_for(0.5, s);
  EXPECT_EQ(fix.port.sent_with_id(1026).back().data[2], 0x04);  // failure: do not display
  s.flags = 0;
  s.gyro_present = false;  // a sample without the gyro (e.g. the gyro missing from a recording)
  EXPECT_EQ(body_rate_status(s), DataStatus::kSensorFault);
}
