#include "components/accel_monitor/accel_monitor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <cstdio>
#include <random>
#include <utility>

using namespace strapdown;

namespace {
// The gates one sample at a time, at the times a test names. The gentle-turn gate needs a stream
// of headings (its line, its noise, its resolution after a turn: tested below with Stream), so
// it is off here.
NodeConfig per_sample_config() {
  NodeConfig config;
  config.monitor.sustained_turn_rate_deg_s = 0.0;
  return config;
}
struct Rig {
  NodeConfig config = per_sample_config();
  SolutionQueue in, out;
  AccelMonitor monitor{config.monitor, config.attitude, in, out};
  AttitudeSolution at(double t_s, double acc_norm_g = 1.0, double rate_deg_s = 0.0, FlagWord flags = 0) {
    AttitudeSolution s;
    s.time_ns = from_seconds(t_s);
    s.acc_g = s.acc_filtered_g = {0, 0, -acc_norm_g};
    s.heading_rate_deg_s = rate_deg_s;
    s.rates_known = true;
    s.attitude_valid = true;  // as attitude_heading says for good sensors
    s.flags = flags;
    monitor.assess(s);
    return s;
  }
};
}  // namespace

TEST(AccelMonitor, HeadingIsInvalidUntilTheHoldTimeHasPassedAfterStart) {
  Rig r;
  EXPECT_FALSE(r.at(0.0).heading_valid);
  EXPECT_TRUE(r.at(1.99).flags & flag::kHoldOff);
  EXPECT_TRUE(r.at(2.0).heading_valid);
}

TEST(AccelMonitor, AccelGateFiresAboveThresholdOnly) {
  Rig r;
  r.at(0.0);
  EXPECT_TRUE(r.at(3.0, 1.029).heading_valid);
  const AttitudeSolution s = r.at(3.01, 1.031);
  EXPECT_TRUE(s.flags & flag::kAccelGate);
  EXPECT_FALSE(s.flags & flag::kTurnGate);
  EXPECT_FALSE(s.heading_valid);
  EXPECT_TRUE(r.at(3.02, 0.969).flags & flag::kAccelGate);  // below 1 g counts too
}

TEST(AccelMonitor, TurnGateFiresAboveThresholdIndependently) {
  Rig r;
  r.at(0.0);
  EXPECT_TRUE(r.at(3.0, 1.0, 1.49).heading_valid);
  const AttitudeSolution s = r.at(3.01, 1.0, -1.51);
  EXPECT_TRUE(s.flags & flag::kTurnGate);
  EXPECT_FALSE(s.flags & flag::kAccelGate);
  EXPECT_FALSE(s.heading_valid);
}

TEST(AccelMonitor, ValidAgainOnlyAfterEveryGateIsQuietForTheHoldTime) {
  Rig r;
  r.at(0.0);
  r.at(10.0, 1.1);          // accel
  r.at(11.0, 1.0, 3.0);     // then turn
  EXPECT_FALSE(r.at(12.5).heading_valid);
  EXPECT_TRUE(r.at(12.5).flags & flag::kHoldOff);
  EXPECT_FALSE(r.at(12.99).heading_valid);
  EXPECT_TRUE(r.at(13.0).heading_valid);
}

TEST(AccelMonitor, AnyHeadingInvalidatingFlagRestartsTheHold) {
  Rig r;
  r.at(0.0);
  EXPECT_TRUE(r.at(5.0).heading_valid);
  EXPECT_FALSE(r.at(5.01, 1.0, 0.0, flag::kMagStuck).heading_valid);
  EXPECT_FALSE(r.at(6.0).heading_valid);
  EXPECT_TRUE(r.at(7.01).heading_valid);
}

TEST(AccelMonitor, ThresholdsAndHoldComeFromConfig) {
  NodeConfig config;
  config.monitor.accel_threshold_g = 0.1;
  config.monitor.turn_rate_threshold_deg_s = 5.0;
  config.monitor.hold_time_s = 0.5;
  SolutionQueue in, out;
  AccelMonitor m(config.monitor, config.attitude, in, out);
  AttitudeSolution s;
  s.acc_filtered_g = {0, 0, -1.05};
  s.heading_rate_deg_s = 4.0;
  s.rates_known = true;
  m.assess(s);
  s.time_ns = from_seconds(0.5);
  s.flags = 0;
  m.assess(s);
  EXPECT_TRUE(s.heading_valid);
}

TEST(AccelMonitor, NonFiniteAccelerationCountsAsCorrupted) {
  Rig r;
  r.at(0.0);
  AttitudeSolution s;
  s.time_ns = from_seconds(5);
  s.acc_filtered_g = {NAN, 0, -1};
  s.rates_known = true;
  r.monitor.assess(s);
  EXPECT_TRUE(s.flags & flag::kAccelGate);
}

TEST(AccelMonitor, TheGateJudgesTheLowPassedAccelerationNotTheVibratingSample) {
  Rig r;
  r.at(0.0);
  AttitudeSolution s;
  s.time_ns = from_seconds(5.0);
  s.acc_g = {0.2, -0.25, -1.3};      // one sample of engine vibration
  s.acc_filtered_g = {0, 0, -1.01};  // what the filter makes of it
  s.rates_known = true;
  r.monitor.assess(s);
  EXPECT_FALSE(s.flags & flag::kAccelGate);
}

TEST(AccelMonitor, ARateNotKnownYetIsNotQuiet) {
  Rig r;
  r.at(0.0);
  AttitudeSolution s;
  s.time_ns = from_seconds(5.0);
  s.rates_known = false;  // start, gap or fault: heading_rate_deg_s = 0 means nothing
  r.monitor.assess(s);
  EXPECT_TRUE(s.flags & flag::kTurnGate);
  EXPECT_FALSE(s.heading_valid);
  EXPECT_FALSE(s.attitude_valid);
}

TEST(AccelMonitor, DipChangingFasterThanTheThresholdTripsTheTurnGateAtRollIn) {
  Rig r;
  r.at(0.0);
  AttitudeSolution s;
  s.time_ns = from_seconds(5.0);
  s.rates_known = true;
  s.attitude_valid = true;
  s.dip_rate_deg_s = -2.1;  // rolling: the heading rate has not built up yet
  r.monitor.assess(s);
  EXPECT_TRUE(s.flags & flag::kTurnGate);
  EXPECT_FALSE(s.attitude_valid);
  AttitudeSolution slower;
  slower.time_ns = from_seconds(5.01);
  slower.rates_known = true;
  slower.dip_rate_deg_s = 1.9;
  r.monitor.assess(slower);
  EXPECT_FALSE(slower.flags & flag::kTurnGate);
}

TEST(AccelMonitor, CompassOnlyAttitudeIsInvalidInATurnAndItsHoldButNotForAMagneticDisturbance) {
  Rig r;
  r.at(0.0);
  EXPECT_TRUE(r.at(3.0).attitude_valid);
  EXPECT_FALSE(r.at(4.0, 1.0, 3.0).attitude_valid);  // turning: the accelerometer reads level
  AttitudeSolution held = r.at(5.99);
  EXPECT_FALSE(held.attitude_valid);
  EXPECT_TRUE(held.flags & flag::kHoldOff);  // the attitude's hold is inside the heading's
  EXPECT_TRUE(r.at(6.0).attitude_valid);
  EXPECT_FALSE(r.at(7.0, 1.1).attitude_valid);  // accelerating
  EXPECT_TRUE(r.at(9.0).attitude_valid);
  const AttitudeSolution disturbed = r.at(10.0, 1.0, 0.0, flag::kMagDisturbance);
  EXPECT_FALSE(disturbed.heading_valid);
  EXPECT_TRUE(disturbed.attitude_valid);  // the field does not touch the tilt
  const AttitudeSolution after = r.at(11.0);
  EXPECT_FALSE(after.heading_valid);
  EXPECT_TRUE(after.attitude_valid);
}

TEST(AccelMonitor, AccelerometerFaultInvalidatesTheAttitudeAndRestartsItsHold) {
  Rig r;
  r.at(0.0);
  AttitudeSolution s = r.at(5.0, 1.0, 0.0, flag::kAccStuck);
  EXPECT_FALSE(s.attitude_valid);
  EXPECT_FALSE(r.at(6.9).attitude_valid);
  EXPECT_TRUE(r.at(7.0).attitude_valid);
}

TEST(AccelMonitor, TimeGoingBackwardRestartsTheHoldFromThenNotFromTheFuture) {
  Rig r;
  r.at(0.0);
  r.at(100.0, 1.1);                       // disturbed at t = 100 s
  EXPECT_FALSE(r.at(50.0).heading_valid);  // the clock jumped back to 50 s
  EXPECT_TRUE(r.at(52.0).heading_valid);   // hold time after the jump, not 50 s of it
}

// Issue 9 item 5 (one counter shape) and the lesson of a monitor that held a real sensor invalid
// on 100 % of its samples: the counters say how often each gate closed.
TEST(AccelMonitor, CountsHowOftenEachGateHeldTheOutputsInvalid) {
  Rig r;
  r.at(0.0);                  // start-up: held off
  r.at(1.0);                  // held off
  r.at(3.0);                  // valid
  r.at(3.01, 1.05);           // accel gate
  r.at(3.02, 1.0, 3.0);       // turn gate
  r.at(3.03, 1.05, 3.0);      // both
  r.at(4.0);                  // held off after them
  const AccelMonitor::Counters& c = r.monitor.counters();
  EXPECT_EQ(c.assessed, 7u);
  EXPECT_EQ(c.accel_gate, 2u);
  EXPECT_EQ(c.turn_gate, 2u);
  EXPECT_EQ(c.held_off, 3u);
  EXPECT_EQ(c.heading_invalid, 6u);
  EXPECT_EQ(c.attitude_invalid, 6u);
}

namespace {
// 100 Hz of a load factor 1 g + excess_g(t) from t0_s to t1_s, the rates known and quiet; returns
// the share of samples with the accel gate closed after the first second (the window filled).
template <class Excess>
double accel_gate_share(Rig& r, double t0_s, double t1_s, Excess excess_g) {
  int closed = 0, n = 0;
  for (double t = t0_s; t < t1_s; t += 0.01) {
    const AttitudeSolution s = r.at(t, 1.0 + excess_g(t));
    if (t < t0_s + 1.0) continue;
    ++n;
    if (s.flags & flag::kAccelGate) ++closed;
  }
  return n > 0 ? static_cast<double>(closed) / n : -1.0;
}
constexpr double kTwoPi = 6.283185307179586;
}  // namespace

// Chop: the load factor swings +/-0.032 g about 1 g (above the 0.03 g threshold at every crest)
// with no sustained change. The mean over the window is ~0 and the rms 0.023 g, under 0.025: the
// accelerometer's vertical is not moved by a load along it, so the gate stays open.
TEST(AccelMonitor, ZeroMeanChopAboveTheThresholdAtItsCrestsDoesNotCloseTheGate) {
  Rig r;
  const double share = accel_gate_share(r, 0.0, 20.0, [](double t) { return 0.032 * std::sin(kTwoPi * 0.5 * t); });
  EXPECT_EQ(share, 0.0);
}

// Rough air: +/-0.06 g about 1 g, the mean still ~0 but the rms 0.042 g: turbulence that rolls
// and pitches the aircraft in ways the accelerometer cannot follow. The gate stays closed.
TEST(AccelMonitor, RoughAirClosesTheGateThoughTheMeanLoadFactorIsOneG) {
  Rig r;
  const double share = accel_gate_share(r, 0.0, 20.0, [](double t) { return 0.06 * std::sin(kTwoPi * 0.7 * t); });
  EXPECT_GT(share, 0.95);
}

// A pull-up: a sustained +0.1 g from t = 10 s. The window's mean crosses 0.03 g within ~0.35 s
// (it is an exponential window of 1 s); the old per-sample gate took one sample.
TEST(AccelMonitor, ASustainedLoadFactorClosesTheGateWithinHalfASecond) {
  Rig r;
  double closed_at_s = -1.0;
  for (double t = 0.0; t < 12.0; t += 0.01) {
    const AttitudeSolution s = r.at(t, t >= 10.0 ? 1.1 : 1.0);
    if (t >= 10.0 && closed_at_s < 0.0 && (s.flags & flag::kAccelGate)) closed_at_s = t;
    if (t < 10.0 && t > 3.0) {
      ASSERT_FALSE(s.flags & flag::kAccelGate) << t;
    }
  }
  ASSERT_GT(closed_at_s, 0.0);
  EXPECT_LT(closed_at_s - 10.0, 0.5);
}

// A take-off run at 0.25 g: |a| = 1.031 g, just above the threshold, held. The window's mean gets
// there only after 3.6 s; a load above the threshold for 0.3 s is no gust's crest.
TEST(AccelMonitor, ALoadJustAboveTheThresholdHeldClosesTheGateWithinAThirdOfASecond) {
  Rig r;
  double closed_at_s = -1.0;
  for (double t = 0.0; t < 15.0; t += 0.01) {
    const AttitudeSolution s = r.at(t, t >= 10.0 ? std::hypot(1.0, 0.25) : 1.0);
    if (t >= 10.0 && closed_at_s < 0.0 && (s.flags & flag::kAccelGate)) closed_at_s = t;
  }
  ASSERT_GT(closed_at_s, 0.0);
  EXPECT_LT(closed_at_s - 10.0, 0.35);
}

// Before the rates are known the low-passed force is still settling from its first sample; the
// window starts only once they are, so a start-up transient does not delay the first valid
// heading.
TEST(AccelMonitor, TheWindowStartsWhenTheRatesAreKnownSoAStartUpTransientIsForgotten) {
  Rig r;
  for (double t = 0.0; t < 0.8; t += 0.01) {
    AttitudeSolution s;
    s.time_ns = from_seconds(t);
    s.acc_filtered_g = {0, 0, -(1.0 + 0.3 * std::exp(-t / 0.1))};  // the filters settling
    s.rates_known = false;
    s.attitude_valid = true;
    r.monitor.assess(s);
  }
  bool valid_at_hold = false;
  for (double t = 0.8; t < 2.85; t += 0.01) valid_at_hold = r.at(t).heading_valid;
  EXPECT_TRUE(valid_at_hold);
}

TEST(AccelMonitor, TheRoughnessLimitAndTheWindowComeFromConfig) {
  NodeConfig config;
  config.monitor.accel_roughness_g = 0.05;
  config.monitor.accel_threshold_g = 0.1;  // the crests (0.06 g, 0.47 s above 0.03 g) are not judged
  SolutionQueue in, out;
  AccelMonitor lenient(config.monitor, config.attitude, in, out);
  int closed = 0;
  for (double t = 0.0; t < 20.0; t += 0.01) {
    AttitudeSolution s;
    s.time_ns = from_seconds(t);
    s.acc_filtered_g = {0, 0, -(1.0 + 0.06 * std::sin(kTwoPi * 0.7 * t))};
    s.rates_known = true;
    lenient.assess(s);
    if (t > 2.0 && (s.flags & flag::kAccelGate)) ++closed;
  }
  EXPECT_EQ(closed, 0);  // rms 0.042 g is under a 0.05 g limit
}

// ---- The gentle-turn gate: a stream of compass headings --------------------------------------

namespace {
// A compass heading stream at rate_hz: the indicated heading (integrated from rate_of, plus
// offset_of, plus white noise of sigma_deg on every sample). The turn gate's own rate is the true
// rate, without noise: these tests are of the gentle-turn gate, not of the 0.8 s rate.
struct Stream {
  explicit Stream(NodeConfig c = NodeConfig{}, double rate_hz_ = 100.0, double sigma_deg_ = 0.3, bool gyro = false)
      : config(c), rate_hz(rate_hz_), sigma_deg(sigma_deg_), gyro_present(gyro) {}
  NodeConfig config;
  double rate_hz;
  double sigma_deg;
  bool gyro_present;
  SolutionQueue in, out;
  AccelMonitor monitor{config.monitor, config.attitude, in, out};
  std::mt19937 rng{7};
  double t_s = 0.0;
  struct Counts {
    int samples = 0, valid = 0, turn_gate = 0, hold_off = 0;
    double first_invalid_s = -1.0, first_valid_s = -1.0;
  };
  // Runs until `until_s` with the heading rate rate_of(t) (deg/s), integrating the heading.
  // offset_of(t): a disturbance in the indicated heading the turn gate's window averages out
  // (engine vibration), deg.
  template <class RateOf, class OffsetOf>
  Counts run(double until_s, RateOf rate_of, OffsetOf offset_of) {
    Counts c;
    std::normal_distribution<double> noise(0.0, sigma_deg > 0.0 ? sigma_deg : 1.0);
    const double noise_scale = sigma_deg > 0.0 ? 1.0 : 0.0;
    for (; t_s < until_s; t_s += 1.0 / rate_hz) {
      const double rate = rate_of(t_s);
      heading_deg += rate / rate_hz;
      AttitudeSolution s;
      s.time_ns = from_seconds(t_s);
      s.acc_g = s.acc_filtered_g = {0, 0, -1.0};
      s.heading_mag_deg = std::fmod(heading_deg + offset_of(t_s) + noise_scale * noise(rng) + 720.0, 360.0);
      s.heading_rate_deg_s = rate;
      s.rates_known = t_s >= 0.8 && !(t_s >= gap_from_s && t_s < gap_until_s);
      s.attitude_valid = true;
      s.gyro_present = gyro_present;
      if (t_s >= gyro_fault_from_s) s.flags |= flag::kGyroStuck;
      monitor.assess(s);
      ++c.samples;
      if (s.heading_valid && s.attitude_valid) {
        ++c.valid;
        if (c.first_valid_s < 0) c.first_valid_s = t_s;
      } else if (c.first_invalid_s < 0) {
        c.first_invalid_s = t_s;
      }
      if (s.flags & flag::kTurnGate) ++c.turn_gate;
      if (s.flags & flag::kHoldOff) ++c.hold_off;
    }
    return c;
  }
  template <class RateOf>
  Counts run(double until_s, RateOf rate_of) {
    return run(until_s, rate_of, [](double) { return 0.0; });
  }
  double heading_deg = 40.0;
  double gap_from_s = -1.0, gap_until_s = -1.0;  // the rates unknown (a gap in the input) here
  double gyro_fault_from_s = 1e9;                // the gyro flagged stuck from here
};
}  // namespace

// A 1 deg/s turn at 160 kt banks 8.3 deg under the 1.5 deg/s threshold and the accelerometer
// reads wings level (measured on independent flights: valid 8.4 deg of bank and 19 deg of
// heading off). Its heading's slope over the 5 s window comes clear of the threshold and the
// noise a little after the turn starts (the exponential window's lag), and from then on the
// whole turn is invalid. Measured: 1.7 s (1 deg/s), 2.7 s (0.5), 4.2 s (0.3).
TEST(AccelMonitor, AGentleTurnUnderTheTurnThresholdClosesTheTurnGateAndKeepsItClosed) {
  for (const auto& [rate, within_s] : {std::pair{1.0, 2.0}, {0.5, 3.0}, {0.3, 4.5}, {-0.5, 3.0}}) {
    Stream st;
    const Stream::Counts straight = st.run(30.0, [](double) { return 0.0; });
    EXPECT_GT(straight.valid, straight.samples * 9 / 10) << rate;
    const Stream::Counts turn = st.run(120.0, [rate = rate](double) { return rate; });
    const int valid_in_lag = static_cast<int>(std::lround((turn.first_invalid_s - 30.0) * st.rate_hz));
    std::printf("%.1f deg/s: invalid %.2f s into the turn, valid on %d of %d samples of it\n", rate,
                turn.first_invalid_s - 30.0, turn.valid, turn.samples);
    ASSERT_GT(turn.first_invalid_s, 0.0) << rate;
    EXPECT_LT(turn.first_invalid_s - 30.0, within_s) << rate;
    EXPECT_LE(turn.valid, valid_in_lag + 1) << rate;  // nothing valid after the gate closed
  }
}

TEST(AccelMonitor, AGentleTurnStaysValidWhenTheGateIsConfiguredOffOrAGyroJudgesTurns) {
  NodeConfig off;
  off.monitor.sustained_turn_rate_deg_s = 0.0;
  Stream without(off);
  without.run(30.0, [](double) { return 0.0; });
  const Stream::Counts w = without.run(120.0, [](double) { return 0.5; });
  EXPECT_EQ(w.valid, w.samples);
  Stream with_gyro(NodeConfig{}, 100.0, 0.3, true);
  with_gyro.run(30.0, [](double) { return 0.0; });
  const Stream::Counts g = with_gyro.run(120.0, [](double) { return 0.5; });
  EXPECT_EQ(g.valid, g.samples);
}

// A faulted gyro: the AHRS publishes the compass-only solution, and compass-only rules judge it.
TEST(AccelMonitor, WithAFaultedGyroTheGentleTurnGateJudgesAgain) {
  Stream st(NodeConfig{}, 100.0, 0.3, true);
  st.gyro_fault_from_s = 60.0;
  st.run(30.0, [](double) { return 0.0; });
  const Stream::Counts before = st.run(60.0, [](double) { return 0.5; });
  EXPECT_EQ(before.valid, before.samples);  // gyro usable: the AHRS's business
  const Stream::Counts after = st.run(120.0, [](double) { return 0.5; });
  EXPECT_EQ(after.valid, 0);  // the line ran on: no wait for it
}

// A gap in the input in the middle of a gentle turn: the plain hold ends while the restarted line
// is 2 s old, too young to see 1 deg/s; the outputs wait for it as after a turn.
TEST(AccelMonitor, AGapInAGentleTurnDoesNotShowItValidWhenTheLineRestarts) {
  Stream st(NodeConfig{}, 100.0, 1.0);
  st.gap_from_s = 60.0;
  st.gap_until_s = 60.8;
  st.run(30.0, [](double) { return 0.0; });
  const Stream::Counts turn = st.run(120.0, [](double) { return 1.0; });
  const int valid_in_lag = static_cast<int>(std::lround((turn.first_invalid_s - 30.0) * st.rate_hz));
  EXPECT_LE(turn.valid, valid_in_lag + 1);
}

// Straight and level the gate must not close on the sensor's noise: on a MEMS compass at 50 to
// 285.7 Hz (0.3-1.5 deg of heading noise per sample) and with engine vibration in the heading
// (a 20 Hz line of +/-3 deg, which the slope does not feel: its variance taken as white noise
// would have made the slope's floor 0.7 deg/s, "cannot defend", invalid on every sample).
TEST(AccelMonitor, StraightAndLevelOnANoisyOrVibratingCompassStaysValid) {
  for (const auto& [rate_hz, sigma_deg] : {std::pair{100.0, 0.3}, {100.0, 1.0}, {50.0, 1.0}, {285.7, 1.5}}) {
    Stream st(NodeConfig{}, rate_hz, sigma_deg);
    const Stream::Counts c = st.run(600.0, [](double) { return 0.0; });
    std::printf("%.1f Hz, %.1f deg noise: valid %.2f %%\n", rate_hz, sigma_deg, 100.0 * c.valid / c.samples);
    EXPECT_GT(c.valid, c.samples * 99 / 100) << rate_hz << " Hz " << sigma_deg;
  }
  // Vibration: a 20 Hz line of +/-3 deg in the heading, no white noise.
  Stream vib(NodeConfig{}, 100.0, 0.0);
  const Stream::Counts c = vib.run(300.0, [](double) { return 0.0; },
                                   [](double t) { return 3.0 * std::sin(2 * M_PI * 20.0 * t + 0.3); });
  EXPECT_GT(c.valid, c.samples * 99 / 100);
}

// At 10 Hz a compass with 4 deg of heading noise cannot see a 0.45 deg/s turn (3x the threshold:
// 4 deg of bank at 160 kt) even on a full window (4 sigma of its slope: 0.64 deg/s): it cannot
// defend its heading against one and does not show it valid once its noise is measured (the
// first 5 s: start-up, where the turn gate judges alone) -- not after ten minutes.
TEST(AccelMonitor, ACompassTooNoisyToSeeAGentleTurnIsNeverValid) {
  Stream st(NodeConfig{}, 10.0, 4.0);
  const Stream::Counts c = st.run(600.0, [](double) { return 0.0; });
  std::printf("10 Hz, 4 deg noise: valid on %d of %d samples\n", c.valid, c.samples);
  EXPECT_LT(c.valid, c.samples / 100);  // only before its noise is measured (start-up)
  Stream quiet(NodeConfig{}, 10.0, 0.3);
  const Stream::Counts q = quiet.run(600.0, [](double) { return 0.0; });
  EXPECT_GT(q.valid, q.samples * 98 / 100);
}

// After a standard-rate turn the line starts again and must rule out a turn of 3x the threshold
// before the outputs are valid -- alongside the hold, not after it: on a quiet compass the turn
// gate's hold is the longer and nothing changes; a turn rolled out into a gentle one stays invalid.
TEST(AccelMonitor, AfterATurnTheOutputsWaitForTheLineToRuleOutAGentleTurnAlongsideTheHold) {
  auto standard_then = [](double after_deg_s, double sigma_deg) {
    Stream st(NodeConfig{}, 100.0, sigma_deg);
    st.run(30.0, [](double) { return 0.0; });
    st.run(90.0, [](double) { return 3.0; });
    return st.run(150.0, [after_deg_s](double) { return after_deg_s; });
  };
  const Stream::Counts quiet = standard_then(0.0, 0.05);
  EXPECT_NEAR(quiet.first_valid_s - 90.0, 2.0, 0.02);  // the hold alone
  const Stream::Counts mems = standard_then(0.0, 1.0);
  std::printf("after a 3 deg/s turn: valid again %.2f s (quiet compass), %.2f s (1 deg of noise)\n",
              quiet.first_valid_s - 90.0, mems.first_valid_s - 90.0);
  EXPECT_GT(mems.first_valid_s, quiet.first_valid_s + 0.1);  // held off while the line resolves
  EXPECT_LT(mems.first_valid_s - 90.0, 8.0);
  for (double gentle : {0.5, 0.3}) {
    const Stream::Counts c = standard_then(gentle, 1.0);
    EXPECT_EQ(c.valid, 0) << gentle;
  }
}

// At start-up the filters' settling trips the turn gate once; the gentle-turn gate, its noise not
// measured yet, must not hold the heading off past the hold for it (it did: a MEMS compass at
// rest first valid at 5.4 s instead of 2.9 s) -- the "valid within hold + 1 s" at rest.
TEST(AccelMonitor, AStartUpTransientDoesNotHoldTheHeadingOffPastTheHold) {
  Stream st(NodeConfig{}, 100.0, 1.0);
  const Stream::Counts c = st.run(60.0, [](double t) { return t >= 0.8 && t < 0.9 ? 3.0 : 0.0; });
  std::printf("first valid at %.2f s\n", c.first_valid_s);
  ASSERT_GT(c.first_valid_s, 0.0);
  EXPECT_LE(c.first_valid_s, 0.9 + 2.0 + 0.05);
  EXPECT_GT(c.valid, c.samples * 9 / 10);
}

// ---- The field turning in the body (compass only) ---------------------------------------------

namespace {
// A field at dip 60 deg seen by a body rolled by roll_deg (about x) and yawed by yaw_deg, with
// noise; every other gate quiet.
struct FieldRig {
  NodeConfig config = per_sample_config();
  SolutionQueue in, out;
  AccelMonitor monitor{config.monitor, config.attitude, in, out};
  std::mt19937 rng{3};
  std::normal_distribution<double> noise_G{0.0, 0.007};  // MEMS: 7 mG per axis
  AttitudeSolution at(double t_s, double roll_deg, double yaw_deg = 0.0, bool gyro = false) {
    const double dip = 60.0 * std::numbers::pi / 180.0, r = roll_deg * std::numbers::pi / 180.0,
                 y = yaw_deg * std::numbers::pi / 180.0;
    const Eigen::Vector3d nav(0.5 * std::cos(dip) * std::cos(y), -0.5 * std::cos(dip) * std::sin(y), 0.5 * std::sin(dip));
    const Eigen::Vector3d body(nav.x(), std::cos(r) * nav.y() + std::sin(r) * nav.z(), -std::sin(r) * nav.y() + std::cos(r) * nav.z());
    AttitudeSolution s;
    s.time_ns = from_seconds(t_s);
    s.acc_g = s.acc_filtered_g = {0, 0, -1};
    s.rates_known = true;
    s.attitude_valid = true;
    s.gyro_present = gyro;
    s.mag_cal_G = body + Eigen::Vector3d(noise_G(rng), noise_G(rng), noise_G(rng));
    monitor.assess(s);
    return s;
  }
};
}  // namespace

TEST(AccelMonitor, ASensorPickedUpAndRolledClosesTheTurnGateWithin013Seconds) {
  // Compass only, the tilt is the accelerometer's ~0.2 s late: a hand's 50 deg/s roll was valid
  // and 10-15 deg off before the heading-rate or dip-rate gates saw it. The field's direction
  // leaving where it stood still by 3 deg (5 sigma of its scatter, at least) closes the turn gate.
  FieldRig r;
  double t = 0.0;
  for (; t < 10.0; t += 0.01) ASSERT_FALSE(r.at(t, 0.0).flags & flag::kTurnGate) << "at rest (7 mG of noise), t " << t;
  const double onset_s = t;
  bool closed = false;
  for (; t < onset_s + 0.5 && !closed; t += 0.01) closed = (r.at(t, 50.0 * (t - onset_s)).flags & flag::kTurnGate) != 0;
  EXPECT_TRUE(closed);
  EXPECT_LT(t - onset_s, 0.13) << "closed once the body had rolled " << 50.0 * (t - onset_s) << " deg";
  // Put down at the new attitude: open again once the field has stood still there for 1 s.
  const double rolled_deg = 50.0 * (t - onset_s);
  const double rest_s = t;
  for (; t < rest_s + 0.9; t += 0.01) ASSERT_TRUE(r.at(t, rolled_deg).flags & flag::kTurnGate) << t;
  for (; t < rest_s + 10.0; t += 0.01) {
    const bool closed_now = (r.at(t, rolled_deg).flags & flag::kTurnGate) != 0;
    if (t > rest_s + 1.2) {
      ASSERT_FALSE(closed_now) << "at rest again, " << t - rest_s << " s after";
    }
  }
}

TEST(AccelMonitor, ASlowTurnBeforeDoesNotBlindTheFieldRotationGateToAFastRoll) {
  // A minute of yaw at 1, 2 and 2.8 deg/s (the field's lag behind its means under the limit) and
  // then a 50 deg/s roll: closed as fast as from rest. Measured from the scatter about the still
  // mean, the slow turn was taken for noise and the limit rose: 0.18-0.44 s, 22 deg rolled.
  for (const double yaw_dps : {1.0, 2.0, 2.8}) {
    FieldRig r;
    double t = 0.0;
    for (; t < 60.0; t += 0.01) r.at(t, 0.0, yaw_dps * t);
    const double yaw_deg = yaw_dps * t;
    // 6 s still: the still mean has caught up with where the turn stopped.
    for (; t < 66.0; t += 0.01) r.at(t, 0.0, yaw_deg);
    ASSERT_FALSE(r.at(t, 0.0, yaw_deg).flags & flag::kTurnGate) << yaw_dps;
    const double onset_s = t;
    bool closed = false;
    for (; t < onset_s + 0.5 && !closed; t += 0.01) closed = (r.at(t, 50.0 * (t - onset_s), yaw_deg).flags & flag::kTurnGate) != 0;
    EXPECT_LT(t - onset_s, 0.13) << "after " << yaw_dps << " deg/s of yaw";
  }
}

TEST(AccelMonitor, AGentleTurnDoesNotCloseTheFieldRotationGateAndAGyroLeavesItToTheAhrs) {
  // 0.5 deg/s of heading turns the field ~0.5 deg behind its 2 s mean at dip 60 (up to 1 deg at
  // dip 0): not the body picked up. (A
  // gentle turn is the gentle-turn gate's to judge, and it is off in this rig.) With a usable gyro
  // the AHRS sees motion on the gyro itself.
  FieldRig turning;
  for (double t = 0.0; t < 60.0; t += 0.01) {
    ASSERT_FALSE(turning.at(t, 0.0, 0.5 * t).flags & flag::kTurnGate) << t;
  }
  FieldRig with_gyro;
  for (double t = 0.0; t < 12.0; t += 0.01) {
    ASSERT_FALSE(with_gyro.at(t, t < 10.0 ? 0.0 : 50.0 * (t - 10.0), 0.0, true).flags & flag::kTurnGate) << t;
  }
}
