#include "components/accel_monitor/accel_monitor.hpp"

#include <gtest/gtest.h>

using namespace strapdown;

namespace {
struct Rig {
  NodeConfig config;
  SolutionQueue in, out;
  AccelMonitor monitor{config.monitor, in, out};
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
  AccelMonitor m(config.monitor, in, out);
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
  AccelMonitor lenient(config.monitor, in, out);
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
