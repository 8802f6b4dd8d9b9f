// The simulator's flights: body rates consistent with the attitude flown, and the disturbances of
// real flight (issue 10) doing what the README says.
#include "platform/sim/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "interfaces/frames.hpp"

using namespace strapdown;
using namespace strapdown::sim;

namespace {
ProfileOptions turn(double kt) {
  ProfileOptions p;
  p.kind = ProfileKind::kTurn;
  p.speed_kt = kt;
  p.straight_s = 10;
  p.turn_s = 30;
  return p;
}
}  // namespace

TEST(Trajectory, BodyRatesInACoordinatedTurnAreTheEulerKinematicsOfTheBank) {
  const Trajectory t(turn(100.0));
  const TurnTimeline tl = *t.turn_timeline();
  const double at = tl.bank_established_s + 5.0;
  const VehicleState s = t.at(at);
  const Eigen::Vector3d w = t.body_rate_dps(at);
  // Steady bank phi, heading rate psi': p = 0, q = psi' sin(phi), r = psi' cos(phi).
  const double phi = deg_to_rad(s.roll_deg);
  EXPECT_NEAR(w.x(), 0.0, 1e-6);
  EXPECT_NEAR(w.y(), s.turn_rate_deg_s * std::sin(phi), 1e-6);
  EXPECT_NEAR(w.z(), s.turn_rate_deg_s * std::cos(phi), 1e-6);
  // Rolling in at 5 deg/s: p = 5 deg/s.
  EXPECT_NEAR(t.body_rate_dps(tl.roll_in_start_s + 1.0).x(), 5.0, 0.05);
}

TEST(Trajectory, ASlippingTurnBanksLessForTheSameRateAndPutsTheBallToTheInside) {
  ProfileOptions p = turn(100.0);
  p.slip_fraction = 0.3;
  const Trajectory slipping(p), coordinated(turn(100.0));
  const double at = coordinated.turn_timeline()->bank_established_s + 5.0;
  EXPECT_NEAR(slipping.at(at).roll_deg, 0.7 * coordinated.at(at).roll_deg, 1e-9);
  EXPECT_NEAR(slipping.at(at).turn_rate_deg_s, coordinated.at(at).turn_rate_deg_s, 1e-9);
  EXPECT_NEAR(coordinated.at(at).specific_force_body_g.y(), 0.0, 1e-9);  // coordinated: no side force
  EXPECT_GT(std::abs(slipping.at(at).specific_force_body_g.y()), 0.02);   // slipping: the ball moves
}

TEST(Trajectory, TurbulenceUpsetsTheAttitudeAndTheLoadAtTheStatedRms) {
  for (Turbulence level : {Turbulence::kLight, Turbulence::kModerate}) {
    ProfileOptions p;
    p.kind = ProfileKind::kCruise;
    p.gust_g = 0.0;
    p.speed_change_kt = 0.0;
    p.turbulence = level;
    const Trajectory t(p);
    double roll_sq = 0, load_sq = 0;
    const int n = 60000;
    for (int i = 0; i < n; ++i) {
      const VehicleState s = t.at(i * 0.01);
      roll_sq += s.roll_deg * s.roll_deg;
      load_sq += (s.specific_force_body_g.norm() - 1.0) * (s.specific_force_body_g.norm() - 1.0);
    }
    const double roll_rms = std::sqrt(roll_sq / n), load_rms = std::sqrt(load_sq / n);
    const bool moderate = level == Turbulence::kModerate;
    EXPECT_NEAR(roll_rms, moderate ? 3.0 : 1.0, moderate ? 1.0 : 0.35);
    EXPECT_NEAR(load_rms, moderate ? 0.15 : 0.05, moderate ? 0.05 : 0.02);
    // The gust bank accelerates the aircraft with its lift: the accelerometer still reads nearly
    // level (a side force far below g sin(roll)).
    double side_max = 0, roll_max = 0;
    for (int i = 0; i < 6000; ++i) {
      const VehicleState s = t.at(i * 0.01);
      side_max = std::max(side_max, std::abs(s.specific_force_body_g.y()));
      roll_max = std::max(roll_max, std::abs(std::sin(deg_to_rad(s.roll_deg))));
    }
    EXPECT_LT(side_max, 0.2 * roll_max);
  }
}

TEST(Trajectory, TheTakeOffRunReadsAsNoseUpToAnAccelerometer) {
  ProfileOptions p;
  p.kind = ProfileKind::kTakeoff;
  p.speed_kt = 60;
  p.straight_s = 5;
  const Trajectory t(p);
  const VehicleState run = t.at(8.0);
  EXPECT_EQ(run.pitch_deg, 0.0);
  EXPECT_NEAR(run.specific_force_body_g.x(), 0.25, 1e-9);
  EXPECT_NEAR(rad_to_deg(std::atan2(run.specific_force_body_g.x(), -run.specific_force_body_g.z())), 14.04, 0.01);
  const double run_s = 60 * 0.514444 / (0.25 * 9.80665);
  const VehicleState climbing = t.at(5 + run_s + p.transition_s + 5);
  EXPECT_NEAR(climbing.pitch_deg, p.climb_deg + 2.0, 1e-9);
}

TEST(Trajectory, ClimbAndDescentPitchWithTheFlightPathAndPullInTheTransitions) {
  ProfileOptions p;
  p.kind = ProfileKind::kClimb;
  p.straight_s = 10;
  p.climb_s = 20;
  const Trajectory t(p);
  EXPECT_NEAR(t.at(5).pitch_deg, 0.0, 1e-9);
  EXPECT_NEAR(t.at(10 + p.transition_s + 10).pitch_deg, p.climb_deg, 1e-9);
  // Pulling up: more than 1 g along body z.
  EXPECT_GT(-t.at(10 + p.transition_s / 2).specific_force_body_g.z(), 1.0);
  const double descent_mid = 10 + 2 * p.transition_s + 20 + 10 + p.transition_s + 10;
  EXPECT_NEAR(t.at(descent_mid).pitch_deg, -p.climb_deg, 1e-9);
}

TEST(Trajectory, ASwingWithARestStopsOnEveryFortyFiveDegreeLineOfTheRose) {
  ProfileOptions p;
  p.kind = ProfileKind::kSwing;
  p.heading_deg = 10.0;
  p.swing_rate_deg_s = 30.0;
  p.rest_s = 8.0;  // then 1.5 s turning to the next line
  const Trajectory t(p);
  for (int line = 0; line < 9; ++line) {
    for (double u : {0.0, 4.0, 7.99}) {
      const VehicleState s = t.at(line * 9.5 + u);
      EXPECT_NEAR(std::remainder(s.heading_deg - (10.0 + 45.0 * line), 360.0), 0.0, 1e-9) << line << " " << u;
      EXPECT_EQ(s.turn_rate_deg_s, 0.0);
    }
    const VehicleState turning = t.at(line * 9.5 + 8.75);  // half way to the next line
    EXPECT_NEAR(std::remainder(turning.heading_deg - (10.0 + 45.0 * line + 22.5), 360.0), 0.0, 1e-9);
    EXPECT_EQ(turning.turn_rate_deg_s, 30.0);
  }
  p.rest_s = 0.0;  // without a rest: the continuous swing, as before
  EXPECT_NEAR(Trajectory(p).at(5.0).heading_deg, 160.0, 1e-9);
}
