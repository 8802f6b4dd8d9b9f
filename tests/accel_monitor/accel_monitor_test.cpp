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
