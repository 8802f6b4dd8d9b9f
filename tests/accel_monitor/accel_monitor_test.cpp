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
    s.acc_g = {0, 0, -acc_norm_g};
    s.heading_rate_deg_s = rate_deg_s;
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
  s.acc_g = {0, 0, -1.05};
  s.heading_rate_deg_s = 4.0;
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
  s.acc_g = {NAN, 0, -1};
  r.monitor.assess(s);
  EXPECT_TRUE(s.flags & flag::kAccelGate);
}

TEST(AccelMonitor, TimeGoingBackwardRestartsTheHoldFromThenNotFromTheFuture) {
  Rig r;
  r.at(0.0);
  r.at(100.0, 1.1);                       // disturbed at t = 100 s
  EXPECT_FALSE(r.at(50.0).heading_valid);  // the clock jumped back to 50 s
  EXPECT_TRUE(r.at(52.0).heading_valid);   // hold time after the jump, not 50 s of it
}
