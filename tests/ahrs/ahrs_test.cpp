// ahrs: the filter maths, the component's modes and validity, and the issue-10 AHRS targets on
// simulated flights through the node's real topology (platform/sim/sim_flight.hpp: simulated
// sensor head -> set/reset -> acquisition -> attitude_heading -> monitors -> ahrs -> output).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "components/ahrs/ahrs.hpp"
#include "libraries/heading_math/heading_math.hpp"
#include "interfaces/frames.hpp"
#include "platform/sim/sim_flight.hpp"
#include "tests/support/csv_table.hpp"

using namespace strapdown;

namespace {

// A level, unaccelerated compass-chain solution at t_s with a gyro reading.
AttitudeSolution level_solution(double t_s, const Eigen::Vector3d& gyro_dps, bool compass_valid = true) {
  AttitudeSolution s;
  s.time_ns = from_seconds(t_s);
  s.gyro_present = true;
  s.gyro_dps = gyro_dps;
  s.acc_g = {0, 0, -1};
  s.mag_cal_G = field_ned(0.5, 60.0, 0.0);  // heading 0
  s.heading_mag_deg = 0.0;
  s.heading_valid = compass_valid;
  s.attitude_valid = true;
  return s;
}

double sigma_deg(double variance) { return rad_to_deg(std::sqrt(variance)); }

// 30 s level and still at 100 Hz: aligned and slaved. Returns the time reached; `s` is the last
// solution.
double align_level(Ahrs& ahrs, AttitudeSolution& s) {
  double t = 0.0;
  for (; t < 30.0; t += 0.01) {
    s = level_solution(t, {0, 0, 0});
    ahrs.process(s);
  }
  return t;
}

// A default AHRS, aligned level (align_level) and ready to fly on from `t_s`.
struct AlignedAhrs {
  NodeConfig config;
  SolutionQueue in, out;
  Ahrs ahrs{config.ahrs, config.attitude, config.monitor, in, out};
  AttitudeSolution s;
  double t_s = align_level(ahrs, s);
};

}  // namespace

TEST(AhrsFilters, EulerAnglesSurviveTheQuaternionRoundTrip) {
  for (double h : {0.0, 45.0, 179.0, 270.0}) {
    for (double p : {-60.0, 0.0, 30.0}) {
      for (double r : {-150.0, -10.0, 0.0, 75.0}) {
        const ahrs::Euler e = ahrs::euler_from(ahrs::quaternion_from(deg_to_rad(h), deg_to_rad(p), deg_to_rad(r)));
        EXPECT_NEAR(wrap_180(rad_to_deg(e.heading_rad) - h), 0.0, 1e-9);
        EXPECT_NEAR(rad_to_deg(e.pitch_rad), p, 1e-9);
        EXPECT_NEAR(wrap_180(rad_to_deg(e.roll_rad) - r), 0.0, 1e-9);
        // The quaternion agrees with DESIGN.md's C_bn: nav down seen in the body.
        const Eigen::Matrix3d c_bn = body_from_ned(deg_to_rad(h), deg_to_rad(p), deg_to_rad(r));
        EXPECT_LT((ahrs::down_in_body(ahrs::quaternion_from(deg_to_rad(h), deg_to_rad(p), deg_to_rad(r))) -
                   c_bn * Eigen::Vector3d::UnitZ()).norm(), 1e-12);
      }
    }
  }
}

TEST(AhrsFilters, IntegratingABodyRateTurnsTheHeadingTheRightWay) {
  // r = +10 deg/s for 9 s, level: heading +90 deg (clockwise from above), for both filters.
  ahrs::FilterInput in;
  in.gyro_rad_s = {0, 0, deg_to_rad(10.0)};
  in.dt_s = 0.01;
  ahrs::MahonyFilter mahony;
  ahrs::MekfFilter mekf;
  mekf.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.01, 0.01, 0.01);
  for (int i = 0; i < 900; ++i) {
    mahony.update(in);
    mekf.update(in);
  }
  EXPECT_NEAR(rad_to_deg(ahrs::euler_from(mahony.attitude()).heading_rad), 90.0, 1e-6);
  EXPECT_NEAR(rad_to_deg(ahrs::euler_from(mekf.attitude()).heading_rad), 90.0, 1e-6);
}

TEST(AhrsFilters, BothFiltersLearnAConstantBiasFromGravityAndHeading) {
  const Eigen::Vector3d bias_dps(0.8, -0.6, 0.5);
  ahrs::MahonyFilter mahony;
  mahony.set_gains({0.2, 0.01, 0.05, 0.002});
  ahrs::MekfFilter mekf;
  mekf.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), deg_to_rad(5.0), deg_to_rad(5.0), deg_to_rad(2.0));
  ahrs::FilterInput in;
  in.gyro_rad_s = bias_dps * kRadPerDeg;  // at rest, level, heading 0
  in.dt_s = 0.01;
  in.down_body = {0, 0, 1};
  in.gravity_weight = 1.0;
  in.have_heading = true;
  in.heading_rad = 0.0;
  for (int i = 0; i < 60000; ++i) {
    mahony.update(in);
    mekf.update(in);
  }
  EXPECT_LT((mekf.bias() * kDegPerRad - bias_dps).norm(), 0.01);
  EXPECT_LT((mahony.bias() * kDegPerRad - bias_dps).norm(), 0.01);
  const ahrs::Euler e = ahrs::euler_from(mekf.attitude());
  EXPECT_LT(std::abs(rad_to_deg(e.roll_rad)), 0.05);
  EXPECT_LT(std::abs(rad_to_deg(e.pitch_rad)), 0.05);
  EXPECT_LT(std::abs(rad_to_deg(e.heading_rad)), 0.05);
}

TEST(AhrsFilters, MekfCovarianceGrowsWhileFreeAndShrinksWithAGravityObservation) {
  ahrs::MekfFilter mekf;
  mekf.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), deg_to_rad(0.1), deg_to_rad(0.1), deg_to_rad(0.01));
  ahrs::FilterInput in;
  in.dt_s = 0.01;
  const double start = mekf.tilt_sigma_rad();
  for (int i = 0; i < 6000; ++i) mekf.update(in);  // 60 s without a reference
  const double free = mekf.tilt_sigma_rad();
  EXPECT_GT(free, 2.0 * start);
  in.gravity_weight = 1.0;
  for (int i = 0; i < 3000; ++i) mekf.update(in);
  EXPECT_LT(mekf.tilt_sigma_rad(), 0.5 * free);
  std::printf("tilt sigma: start %.3f deg, 60 s free %.3f deg, 30 s aided %.3f deg\n", sigma_deg(start * start),
              sigma_deg(free * free), sigma_deg(mekf.tilt_sigma_rad() * mekf.tilt_sigma_rad()));
}

// A gravity observation tilted across the flight path (body y: what a turn's centripetal
// acceleration does) and along it (body x), 2 deg each: with the lateral weight 0 both filters
// follow the along-path part and leave the roll alone; with it 1 they follow both.
TEST(AhrsFilters, ALateralWeightOf0KeepsTheObservationFromMovingTheRollButNotThePitch) {
  const Eigen::Vector3d tilted_down =
      Eigen::Vector3d(std::sin(deg_to_rad(2.0)), -std::sin(deg_to_rad(2.0)), 1.0).normalized();
  for (double lateral_weight : {0.0, 1.0}) {
    ahrs::MekfFilter mekf;
    mekf.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), deg_to_rad(1.0), deg_to_rad(1.0), deg_to_rad(0.01));
    ahrs::MahonyFilter mahony;
    mahony.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero());
    ahrs::FilterInput in;
    in.dt_s = 0.01;
    in.gravity_weight = 1.0;
    in.down_body = tilted_down;
    in.lateral_axis_body = Eigen::Vector3d::UnitY();
    in.lateral_weight = lateral_weight;
    for (int i = 0; i < 6000; ++i) {
      mekf.update(in);
      mahony.update(in);
    }
    for (const Eigen::Quaterniond& q : {mekf.attitude(), mahony.attitude()}) {
      const ahrs::Euler e = ahrs::euler_from(q);
      // down = (sin 2, -sin 2, 1)/n in the body: nose down and left wing down by about 2 deg each
      EXPECT_NEAR(rad_to_deg(e.pitch_rad), -2.0, 0.2) << lateral_weight;
      if (lateral_weight == 0.0) {
        EXPECT_NEAR(rad_to_deg(e.roll_rad), 0.0, 0.02);
      } else {
        EXPECT_NEAR(rad_to_deg(e.roll_rad), -2.0, 0.2);
      }
    }
  }
}

// drift = db x u: a bias estimate 0.3 deg/s short about body y, the field along north-down, drifts
// the field at 0.3 deg/s about y; one update moves the bias there (the axis across the field) and
// leaves the axis along the field alone. A drift the covariance cannot explain is refused.
TEST(AhrsFilters, AGravityNoiseShareBelow1WeighsTheObservationDownAsTheWeightDoes) {
  // The component measures the gravity observation's noise from its innovations (turbulence's
  // upsets, which a coordinated aircraft's accelerometer does not see) and hands the filters the
  // nominal-over-measured share: one update 2 deg off moves each filter as the same weight would,
  // and far less than at share 1.
  const Eigen::Vector3d tilted_down = Eigen::AngleAxisd(deg_to_rad(2.0), Eigen::Vector3d::UnitX()) * Eigen::Vector3d::UnitZ();
  auto roll_after = [&](bool mekf, double weight, double share) {
    ahrs::FilterInput in;
    in.dt_s = 0.01;
    in.down_body = tilted_down;
    in.gravity_weight = weight;
    in.gravity_noise_share = share;
    ahrs::MekfFilter m;
    ahrs::MahonyFilter h;
    m.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), deg_to_rad(1.0), deg_to_rad(10.0), deg_to_rad(0.1));
    h.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero());
    for (int k = 0; k < 100; ++k) mekf ? m.update(in) : h.update(in);
    return std::abs(rad_to_deg(ahrs::euler_from(mekf ? m.attitude() : h.attitude()).roll_rad));
  };
  for (const bool mekf : {true, false}) {
    const double full = roll_after(mekf, 1.0, 1.0);
    const double shared = roll_after(mekf, 1.0, 0.05);
    EXPECT_GT(full, 0.1) << mekf;
    EXPECT_LT(shared, 0.5 * full) << mekf;
    EXPECT_NEAR(shared, roll_after(mekf, 0.05, 1.0), 1e-12) << mekf;
  }
}

TEST(AhrsFilters, AHeadingFromACompassCompensatedWithAnUncertainTiltCountsLessAtAHighDip) {
  // A compass heading compensated with a tilt the filter is 2 deg unsure of is uncertain by
  // tan(dip) times that about the field's horizontal direction: the MEKF takes it as noise of the
  // observation, so the slaving moves the heading less at dip 75 than at dip 0, and not at all
  // less when the field is not given (the heading alone).
  auto heading_after_deg = [](double dip_deg, bool field_given) {
    ahrs::MekfFilter m;
    m.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), deg_to_rad(2.0), deg_to_rad(5.0), deg_to_rad(0.01));
    ahrs::FilterInput in;
    in.dt_s = 0.01;
    in.have_heading = true;
    in.heading_rad = deg_to_rad(5.0);
    if (field_given) in.heading_field_body = field_ned(0.5, dip_deg, 0.0);
    m.update(in);
    return rad_to_deg(ahrs::euler_from(m.attitude()).heading_rad);
  };
  const double alone = heading_after_deg(75.0, false);
  EXPECT_NEAR(heading_after_deg(0.0, true), alone, 1e-9);  // no dip: no coupling
  // Measured: the step at dip 75 is 51 % of the heading-alone one, at dip 60 83 %.
  EXPECT_LT(heading_after_deg(75.0, true), 0.6 * alone);
  EXPECT_LT(heading_after_deg(75.0, true), heading_after_deg(60.0, true));
  EXPECT_LT(heading_after_deg(60.0, true), alone);
  EXPECT_GT(heading_after_deg(75.0, true), 0.0);
}

TEST(AhrsFilters, MekfLearnsTheBiasAcrossTheFieldFromItsDriftAndRefusesADriftItCannotExplain) {
  ahrs::MekfFilter mekf;
  mekf.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), deg_to_rad(0.1), deg_to_rad(0.1), deg_to_rad(1.0));
  const Eigen::Vector3d u = Eigen::Vector3d(0.5, 0.0, std::sqrt(0.75));  // dip 60 deg, heading north
  const Eigen::Vector3d true_error = deg_to_rad(0.3) * Eigen::Vector3d::UnitY();
  ASSERT_TRUE(mekf.update_bias_from_field_drift(u, true_error.cross(u), deg_to_rad(0.01), 16.0));
  EXPECT_NEAR(rad_to_deg(mekf.bias().y()), 0.3, 0.01);
  EXPECT_NEAR(u.dot(mekf.bias()), 0.0, 1e-9);  // nothing learned along the field

  ahrs::MekfFilter sure;  // bias known to 0.01 deg/s: a 1 deg/s drift is the field moving
  sure.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), deg_to_rad(0.1), deg_to_rad(0.1), deg_to_rad(0.01));
  const Eigen::Vector3d far = deg_to_rad(1.0) * Eigen::Vector3d::UnitY();
  EXPECT_FALSE(sure.update_bias_from_field_drift(u, far.cross(u), deg_to_rad(0.01), 16.0));
  EXPECT_EQ(sure.bias(), Eigen::Vector3d::Zero());
}

TEST(Ahrs, WithoutAGyroTheCompassSolutionPassesThroughAsMagneticOrNone) {
  NodeConfig config;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  AttitudeSolution s = level_solution(1.0, {0, 0, 0});
  s.gyro_present = false;
  s.pitch_deg = 3.0;
  ahrs.process(s);
  EXPECT_EQ(s.heading_mode, HeadingMode::kMagnetic);
  EXPECT_EQ(s.pitch_deg, 3.0);
  EXPECT_FALSE(s.flags & flag::kAhrs);
  s.heading_valid = false;
  ahrs.process(s);
  EXPECT_EQ(s.heading_mode, HeadingMode::kNone);
}

TEST(Ahrs, AlignsThenSlavesThenRunsFreeAndGoesInvalidAfterTheFreeLimit) {
  NodeConfig config;
  config.ahrs.free_heading_limit_s = 20.0;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  AttitudeSolution s;
  double t = align_level(ahrs, s);
  ASSERT_TRUE(ahrs.attitude_aligned());
  ASSERT_TRUE(ahrs.heading_aligned());
  EXPECT_EQ(s.heading_mode, HeadingMode::kSlaved);
  EXPECT_TRUE(s.flags & flag::kAhrs);
  EXPECT_TRUE(s.heading_valid);
  // A magnetic disturbance: the heading runs free on the gyro, valid, counted...
  double first_invalid_s = -1.0;
  for (double start = t; t < start + 30.0; t += 0.01) {
    s = level_solution(t, {0, 0, 0});
    s.flags |= flag::kMagDisturbance;
    ahrs.process(s);
    if (t < start + 19.9) {
      ASSERT_EQ(s.heading_mode, HeadingMode::kFree) << t;
      ASSERT_TRUE(s.flags & flag::kHeadingFree);
      ASSERT_TRUE(s.heading_valid);
    }
    if (!s.heading_valid && first_invalid_s < 0) first_invalid_s = t - start;
  }
  // ... and invalid once free longer than the limit.
  EXPECT_NEAR(first_invalid_s, 20.0, 0.05);
  EXPECT_TRUE(s.flags & flag::kFreeLimit);
  EXPECT_EQ(s.heading_mode, HeadingMode::kNone);
  EXPECT_TRUE(s.attitude_valid);  // the attitude still has its gravity reference
  EXPECT_EQ(ahrs.counters().free_limit_events, 1u);
  // The compass trustworthy again: slaved after the hold.
  for (double start = t; t < start + 3.0; t += 0.01) {
    s = level_solution(t, {0, 0, 0});
    ahrs.process(s);
  }
  EXPECT_EQ(s.heading_mode, HeadingMode::kSlaved);
  EXPECT_TRUE(s.heading_valid);
}

TEST(Ahrs, AFreeHeadingIsInvalidOnceTheFiltersOwnHeadingSigmaPassesTheLimit) {
  // The same 60 s free on the gyro, with the default sigma limit and with a tight one: the
  // heading's own uncertainty grows with the vertical bias's, and past the limit the heading is
  // not valid, whatever the free time says.
  auto first_invalid_free_s = [](double sigma_limit_deg, AttitudeSolution& s, Ahrs::Counters& counters) {
    NodeConfig config;
    config.ahrs.heading_sigma_limit_deg = sigma_limit_deg;
    SolutionQueue in, out;
    Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
    double t = align_level(ahrs, s);
    EXPECT_EQ(s.heading_mode, HeadingMode::kSlaved);
    double first_invalid_s = -1.0;
    for (double start = t; t < start + 60.0; t += 0.01) {
      s = level_solution(t, {0, 0, 0});
      s.flags |= flag::kMagDisturbance;
      ahrs.process(s);
      if (!s.heading_valid && first_invalid_s < 0) first_invalid_s = t - start;
    }
    counters = ahrs.counters();
    return first_invalid_s;
  };
  AttitudeSolution s;
  Ahrs::Counters counters;
  EXPECT_LT(first_invalid_free_s(2.5, s, counters), 0.0);  // the default: valid for the whole minute
  EXPECT_EQ(s.heading_mode, HeadingMode::kFree);
  EXPECT_TRUE(s.heading_valid);
  const double tight_s = first_invalid_free_s(0.4, s, counters);
  EXPECT_GT(tight_s, 0.5);  // not at once: the slaved heading was known better than 0.4 deg
  EXPECT_LT(tight_s, 59.0);
  EXPECT_FALSE(s.heading_valid);
  EXPECT_TRUE(s.flags & flag::kFreeLimit);
  EXPECT_EQ(s.heading_mode, HeadingMode::kNone);
  EXPECT_TRUE(s.attitude_valid);
  EXPECT_EQ(counters.free_limit_events, 1u);
}

TEST(Ahrs, AnAttitudeTheFilterCannotDefendIsInvalidOnceItsTiltSigmaPassesTheLimit) {
  // Aligned, then 280 s with the accelerometer no gravity reference (|f| = 1.3 g): the
  // gyro carries the attitude and the filter's tilt sigma grows with its bias uncertainty. Past
  // tilt_sigma_limit_deg the attitude (and with it the heading) is invalid, before the 300 s free
  // limit; with the limit out of reach it stays valid for the whole spell.
  auto first_invalid_s = [](double tilt_limit_deg) {
    NodeConfig config;
    config.ahrs.tilt_sigma_limit_deg = tilt_limit_deg;
    SolutionQueue in, out;
    Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
    AttitudeSolution s;
    double t = align_level(ahrs, s);
    EXPECT_TRUE(s.attitude_valid);
    for (const double start = t; t < start + 280.0; t += 0.01) {
      s = level_solution(t, {0, 0, 0});
      s.acc_g = {0, 0, -1.3};
      ahrs.process(s);
      if (!s.attitude_valid) {
        EXPECT_FALSE(s.heading_valid);
        EXPECT_GT(ahrs.tilt_sigma_deg(), tilt_limit_deg);
        return t - start;
      }
    }
    std::printf("tilt sigma after 280 s without gravity: %.3f deg\n", ahrs.tilt_sigma_deg());
    return -1.0;
  };
  const double invalid_after_s = first_invalid_s(NodeConfig{}.ahrs.tilt_sigma_limit_deg);
  EXPECT_GT(invalid_after_s, 5.0);  // the aligned tilt is known far better than 1.5 deg
  EXPECT_LT(invalid_after_s, 270.0);
  EXPECT_LT(first_invalid_s(90.0), 0.0);
}

TEST(Ahrs, TheFirstHeadingIsSnappedToALineThroughTheCompassNotToOneNoisySample) {
  // A MEMS compass (7 mG per axis) at dip 65: 1.9 deg of heading noise per sample. The heading's
  // first valid sample, over 20 noise draws, is within a fraction of a degree of the truth.
  double sum_sq_deg2 = 0.0, worst_deg = 0.0;
  const int runs = 20;
  for (int seed = 1; seed <= runs; ++seed) {
    std::mt19937 rng(static_cast<unsigned>(seed));
    std::normal_distribution<double> noise_G(0.0, 0.007);
    NodeConfig config;
    SolutionQueue in, out;
    Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
    for (double t = 0.0; t < 30.0; t += 0.01) {
      AttitudeSolution s = level_solution(t, {0, 0, 0});
      s.mag_cal_G = field_ned(0.5, 65.0, 0.0) + Eigen::Vector3d(noise_G(rng), noise_G(rng), noise_G(rng));
      ahrs.process(s);
      if (s.heading_valid && s.heading_mode == HeadingMode::kSlaved) {
        const double error_deg = std::abs(wrap_180(s.heading_mag_deg));
        sum_sq_deg2 += error_deg * error_deg;
        worst_deg = std::max(worst_deg, error_deg);
        break;
      }
    }
  }
  const double rms_deg = std::sqrt(sum_sq_deg2 / runs);
  std::printf("first slaved heading over %d draws: rms %.3f deg, worst %.3f deg (one sample: 1.9 deg rms)\n", runs,
              rms_deg, worst_deg);
  EXPECT_LT(rms_deg, 0.6);
  EXPECT_LT(worst_deg, 1.5);
}

TEST(Ahrs, AHeadingPastItsFreeLimitStaysInvalidUntilTheSlavingHasBroughtItBack) {
  // Free past its limit (a disturbance flag for 10 s, limit 5 s) while the heading drifted 4 deg
  // from the compass: slaving resumes at once, and the heading is not valid again until it is
  // within a couple of degrees of the compass -- not at 4 deg off, the moment slaving resumes.
  NodeConfig config;
  config.ahrs.free_heading_limit_s = 5.0;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  AttitudeSolution s;
  double t = align_level(ahrs, s);
  ASSERT_EQ(s.heading_mode, HeadingMode::kSlaved);
  // The compass now says 4 deg (the aircraft turned 4 deg with the magnetometer disturbed, and the
  // gyro was told nothing): the field turned -4 deg in the body.
  const Eigen::Vector3d field_now =
      Eigen::AngleAxisd(deg_to_rad(-4.0), Eigen::Vector3d::UnitZ()).toRotationMatrix() * field_ned(0.5, 60.0, 0.0);
  for (const double start = t; t < start + 10.0; t += 0.01) {
    s = level_solution(t, {0, 0, 0});
    s.mag_cal_G = field_now;
    s.flags |= flag::kMagDisturbance;
    ahrs.process(s);
  }
  ASSERT_FALSE(s.heading_valid);
  ASSERT_TRUE(s.flags & flag::kFreeLimit);
  double first_valid_error_deg = -1.0;
  bool slaved_while_invalid = false;
  for (const double start = t; t < start + 120.0 && first_valid_error_deg < 0.0; t += 0.01) {
    s = level_solution(t, {0, 0, 0});
    s.mag_cal_G = field_now;
    ahrs.process(s);
    if (!s.heading_valid && (s.flags & flag::kHeadingFree) == 0) slaved_while_invalid = true;
    if (s.heading_valid) first_valid_error_deg = std::abs(wrap_180(s.heading_mag_deg - 4.0));
  }
  std::printf("first valid heading after the free limit: %.2f deg from the compass\n", first_valid_error_deg);
  EXPECT_TRUE(slaved_while_invalid);  // it was being slaved while still invalid
  ASSERT_GE(first_valid_error_deg, 0.0);
  EXPECT_LT(first_valid_error_deg, 2.5);
  EXPECT_EQ(s.heading_mode, HeadingMode::kSlaved);
}

TEST(Ahrs, AGyroFaultFallsBackToTheCompassSolutionAndRealigns) {
  NodeConfig config;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  AttitudeSolution s;
  double t = 0.0;
  for (; t < 20.0; t += 0.01) {
    s = level_solution(t, {0, 0, 0});
    ahrs.process(s);
  }
  ASSERT_TRUE(ahrs.attitude_aligned());
  s = level_solution(t, {0, 0, 0});
  s.flags |= flag::kGyroStuck;
  s.attitude_valid = false;  // what the compass chain said
  ahrs.process(s);
  EXPECT_FALSE(s.attitude_valid);
  EXPECT_FALSE(s.flags & flag::kAhrs);
  EXPECT_TRUE(s.flags & flag::kAhrsAligning);
  EXPECT_EQ(ahrs.counters().gyro_fault_samples, 1u);
  t += 0.01;
  s = level_solution(t, {0, 0, 0});
  ahrs.process(s);
  EXPECT_FALSE(ahrs.attitude_aligned()) << "after a fault the attitude is aligned again before use";
  EXPECT_EQ(ahrs.counters().alignments, 2u);
}

TEST(Ahrs, AGapLongerThanMaxGapRestartsTheAlignment) {
  NodeConfig config;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  AttitudeSolution s;
  double t = 0.0;
  for (; t < 20.0; t += 0.01) {
    s = level_solution(t, {0, 0, 0});
    ahrs.process(s);
  }
  ASSERT_TRUE(ahrs.attitude_aligned());
  s = level_solution(t + 0.5, {0, 0, 0});
  ahrs.process(s);
  EXPECT_FALSE(ahrs.attitude_aligned());
  EXPECT_EQ(ahrs.counters().gaps, 1u);
  EXPECT_EQ(s.heading_mode, HeadingMode::kMagnetic);  // the compass solution meanwhile
}

TEST(Ahrs, At10HzWithJitterTheStepsAreNotGapsButAHalfSecondIs) {
  // 10 Hz with +-5 % of time-stamp jitter: half the steps are longer than the default max_gap_s
  // (0.1 s), and the filter restarted at every other sample. The gap is judged against the learnt
  // sample period too (2.5 periods), so it aligns and stays aligned; a 0.5 s hole is still a gap.
  NodeConfig config;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter_s(-0.005, 0.005);
  AttitudeSolution s;
  double t = 0.0;
  for (int k = 0; k < 600; ++k) {
    s = level_solution(0.1 * k + jitter_s(rng), {0, 0, 0});
    ahrs.process(s);
    t = 0.1 * k;
  }
  EXPECT_EQ(ahrs.counters().gaps, 0u);
  EXPECT_EQ(ahrs.counters().alignments, 1u);
  EXPECT_TRUE(ahrs.attitude_aligned());
  EXPECT_TRUE(s.attitude_valid);
  s = level_solution(t + 0.6, {0, 0, 0});
  ahrs.process(s);
  EXPECT_EQ(ahrs.counters().gaps, 1u);
  EXPECT_FALSE(ahrs.attitude_aligned());
}

TEST(Ahrs, WhileAligningTheCompassSolutionIsInvalidTheMomentTheGyroSeesTheBodyMove) {
  // A sensor at rest, then picked up and rolled at 30 deg/s for half a second, before the filter
  // has aligned: the compass-only solution published meanwhile lags the accelerometer by ~0.2 s
  // and would be valid and degrees off before the compass chain's gates see it. The gyro sees it:
  // invalid within 0.03 s, held for monitor.hold_time_s after the motion. Neither the gyro's bias
  // (unknown while aligning, up to 1.5 deg/s here) nor 1 deg/s of 40 Hz engine vibration sampled
  // at 100 Hz is taken for motion.
  NodeConfig config;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  const Eigen::Vector3d bias_dps{1.5, -1.0, 0.5};
  auto gyro_at = [&](double t) {
    return bias_dps + Eigen::Vector3d::Constant(std::sin(2.0 * std::numbers::pi * 40.0 * t));
  };
  AttitudeSolution s;
  double t = 0.0;
  for (; t < 3.0; t += 0.01) {
    s = level_solution(t, gyro_at(t));
    ahrs.process(s);
    ASSERT_TRUE(s.attitude_valid) << "at rest, t " << t;
  }
  ASSERT_FALSE(ahrs.attitude_aligned());
  const double motion_end_s = 3.5;
  for (; t < motion_end_s; t += 0.01) {
    s = level_solution(t, gyro_at(t) + Eigen::Vector3d(30.0, 0.0, 0.0));
    ahrs.process(s);  // the compass chain has not seen it: its solution says valid
    if (t > 3.03) {
      ASSERT_FALSE(s.attitude_valid) << "moving, t " << t;
      ASSERT_FALSE(s.heading_valid) << "moving, t " << t;
    }
  }
  for (; t < motion_end_s + config.monitor.hold_time_s - 0.05; t += 0.01) {
    s = level_solution(t, gyro_at(t));
    ahrs.process(s);
    ASSERT_FALSE(s.attitude_valid) << "within the hold, t " << t;
  }
  for (; t < 8.0; t += 0.01) {
    s = level_solution(t, gyro_at(t));
    ahrs.process(s);
    // the 0.05 s rate's tail (0.12 s to fall under 3 deg/s), then the hold: nothing more
    if (t > motion_end_s + config.monitor.hold_time_s + 0.15) {
      ASSERT_TRUE(s.attitude_valid) << "after the hold, t " << t;
    }
  }
  ASSERT_FALSE(ahrs.attitude_aligned()) << "the test is of the aligning fallback";
}

TEST(Ahrs, AStartUpInMotionIsNotTakenForMotionOnceTheGyroHasStayedSteady) {
  // Started while turning at 20 deg/s: the first "still" rate is the turn's. Once the rate has
  // stayed steady (at rest after the turn) it is the new still one, and the compass solution is
  // passed through again -- not held invalid for as long as the first rate is remembered.
  NodeConfig config;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  AttitudeSolution s;
  double t = 0.0;
  for (; t < 1.0; t += 0.01) {
    s = level_solution(t, {0.0, 0.0, 20.5});
    ahrs.process(s);
  }
  bool invalid_after_the_turn = false;
  for (; t < 12.0; t += 0.01) {
    s = level_solution(t, {0.0, 0.0, 0.5});
    ahrs.process(s);
    if (t < 1.5) invalid_after_the_turn = invalid_after_the_turn || !s.attitude_valid;
    if (t > 10.0) {
      ASSERT_TRUE(s.attitude_valid) << t;
    }
  }
  EXPECT_TRUE(invalid_after_the_turn) << "the rate's change after start-up is motion";
}

TEST(Ahrs, AtRestAfterTheSensorWasTurnedByHandTheCompassSolutionIsPassedThroughAgain) {
  // A sensor at rest, turned 90 deg by hand in 3 s, put down. The 10 s turn means that judge a
  // gentle turn held while aligning must not take the hand's turn for one: they skip what the gyro
  // sees as motion, and the compass solution is passed through again as soon as the compass chain
  // says it is valid -- not held invalid for the ~30 s the hand's 30 deg/s takes to leave them.
  NodeConfig config;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  const Eigen::Vector3d bias_dps{0.2, -0.1, 0.3};
  AttitudeSolution s;
  double t = 0.0;
  auto step = [&](double gyro_z_dps, double compass_rate_dps, bool chain_valid) {
    s = level_solution(t, bias_dps + Eigen::Vector3d(0.0, 0.0, gyro_z_dps), chain_valid);
    s.heading_rate_deg_s = compass_rate_dps;
    s.attitude_valid = chain_valid;
    if (!chain_valid) s.flags |= flag::kTurnGate;
    ahrs.process(s);
  };
  for (; t < 3.0; t += 0.01) step(0.0, 0.0, true);
  for (; t < 6.0; t += 0.01) step(30.0, 30.0, false);
  // The compass chain's heading rate is a slope over its window: it lets the turn go over 5 s,
  // its turn gate (1.5 deg/s) and hold after that.
  const double chain_valid_s = 6.0 + 5.0 * (1.0 - 1.5 / 30.0) + config.monitor.hold_time_s;
  for (; t < 20.0; t += 0.01) {
    const double tail_dps = std::max(0.0, 30.0 * (1.0 - (t - 6.0) / 5.0));
    step(0.0, tail_dps, t >= chain_valid_s);
    if (t >= chain_valid_s) {
      ASSERT_TRUE(s.attitude_valid) << t;
    }
  }
  ASSERT_FALSE(ahrs.attitude_aligned()) << "the test is of the aligning fallback";
}

TEST(Ahrs, NotAlignedWhileTheCompassChainSeesATurnAtStartUp) {
  // A restart in a coordinated turn: the accelerometer reads level, the compass turn gate is set.
  // The AHRS must not align to "wings level".
  NodeConfig config;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  for (double t = 0.0; t < 60.0; t += 0.01) {
    AttitudeSolution s = level_solution(t, {0, 0, 3.0});
    s.flags |= flag::kTurnGate;
    s.heading_valid = false;
    ahrs.process(s);
    ASSERT_FALSE(s.flags & flag::kAhrs) << t;
  }
  EXPECT_FALSE(ahrs.attitude_aligned());
}

// ---- The issue-10 targets, through the real topology ------------------------------------------

namespace {

struct FlightStats {
  long samples = 0, ahrs_attitude_valid = 0, heading_valid = 0, after_first_valid = 0, valid_after_first_valid = 0;
  double bank_error_max = 0, pitch_error_max = 0, heading_error_end = 0;
  bool heading_was_valid = false;
};

sim::ProfileOptions turn_360(double kt) {
  sim::ProfileOptions p;
  p.kind = sim::ProfileKind::kTurn;
  p.speed_kt = kt;
  p.turn_rate_deg_s = 3.0;
  p.straight_s = 40.0;
  const double bank_deg = rad_to_deg(std::atan(kt * 0.514444 * deg_to_rad(3.0) / 9.80665));
  p.turn_s = 360.0 / 3.0 - bank_deg / p.roll_rate_deg_s;
  return p;
}

}  // namespace

TEST(AhrsFlight, StandardRate360TurnsFrom60To160KtStayValidWithBankWithin1DegAndHeadingWithin2Deg) {
  std::printf("%6s %6s %6s %10s %10s %12s\n", "dip", "kt", "bank", "valid %", "bank err", "hdg err end");
  for (const auto& [dip, kt] : {std::pair{60.0, 60.0}, {60.0, 100.0}, {60.0, 130.0}, {60.0, 160.0}, {-66.0, 100.0}, {20.0, 160.0}}) {
    NodeConfig config;
    config.gyro.present = true;
    config.sim.dip_deg = dip;
    const sim::ProfileOptions p = turn_360(kt);
    const sim::Trajectory trajectory(p);
    const sim::TurnTimeline tl = *trajectory.turn_timeline();
    const double end_s = tl.roll_out_end_s + 10.0;
    FlightStats f;
    sim::fly(config, p, end_s + 0.01, [&](const sim::FlightSample& x) {
      const double t = to_seconds(x.solution.time_ns);
      if (t < tl.roll_in_start_s - 5.0) return;  // aligned and slaved well before the turn
      ++f.samples;
      const AttitudeSolution& s = x.solution;
      if (s.attitude_valid && (s.flags & flag::kAhrs)) ++f.ahrs_attitude_valid;
      if (s.heading_valid) ++f.heading_valid;
      f.bank_error_max = std::max(f.bank_error_max, std::abs(wrap_180(s.roll_deg - x.truth.roll_deg)));
      f.pitch_error_max = std::max(f.pitch_error_max, std::abs(s.pitch_deg - x.truth.pitch_deg));
      if (t > tl.roll_out_end_s && t < tl.roll_out_end_s + 0.5) {
        f.heading_error_end = std::abs(wrap_180(s.heading_mag_deg - x.truth_heading_mag_deg));
      }
    });
    const double valid_pct = 100.0 * static_cast<double>(std::min(f.ahrs_attitude_valid, f.heading_valid)) /
                             static_cast<double>(f.samples);
    std::printf("%6.0f %6.0f %6.1f %10.2f %10.3f %12.3f\n", dip, kt, tl.bank_deg, valid_pct, f.bank_error_max, f.heading_error_end);
    EXPECT_EQ(f.ahrs_attitude_valid, f.samples) << kt << " kt";
    EXPECT_EQ(f.heading_valid, f.samples) << kt << " kt";
    EXPECT_LE(f.bank_error_max, 1.0) << kt << " kt";
    EXPECT_LE(f.pitch_error_max, 1.0) << kt << " kt";
    EXPECT_LE(f.heading_error_end, 2.0) << kt << " kt";
  }
}

TEST(AhrsFlight, CompassOnlyModeOnTheSameTurnShowsWhyTheGyroIsNeeded) {
  // The same sensor data without the gyro: the accelerometer's roll stays near level in the bank.
  NodeConfig config;
  const sim::ProfileOptions p = turn_360(100.0);
  const sim::TurnTimeline tl = *sim::Trajectory(p).turn_timeline();
  double roll_in_bank = 0.0;
  sim::fly(config, p, tl.roll_out_start_s, [&](const sim::FlightSample& x) {
    if (to_seconds(x.solution.time_ns) > tl.bank_established_s + 5.0) roll_in_bank = x.solution.roll_deg;
    EXPECT_NE(x.solution.heading_mode, HeadingMode::kSlaved);
  });
  EXPECT_LT(std::abs(roll_in_bank), 1.0) << "accelerometer roll in a " << tl.bank_deg << " deg bank";
}

TEST(AhrsFlight, EngineVibrationAndLightTurbulenceStraightAndLevelAttitudeValidAndRight) {
  NodeConfig config;
  config.gyro.present = true;
  config.sim.vibration_g = 0.3;
  config.sim.vibration_dps = 1.0;
  sim::ProfileOptions p;
  p.kind = sim::ProfileKind::kCruise;
  p.gust_g = 0.0;
  p.speed_change_kt = 0.0;
  p.turbulence = sim::Turbulence::kLight;
  FlightStats f;
  double first_aligned_s = -1.0;
  sim::fly(config, p, 180.0, [&](const sim::FlightSample& x) {
    const AttitudeSolution& s = x.solution;
    const bool ahrs_valid = s.attitude_valid && (s.flags & flag::kAhrs);
    if (ahrs_valid && first_aligned_s < 0) first_aligned_s = to_seconds(s.time_ns);
    if (first_aligned_s < 0) return;
    ++f.samples;
    if (ahrs_valid) ++f.ahrs_attitude_valid;
    if (ahrs_valid) {
      f.bank_error_max = std::max(f.bank_error_max, std::abs(wrap_180(s.roll_deg - x.truth.roll_deg)));
      f.pitch_error_max = std::max(f.pitch_error_max, std::abs(s.pitch_deg - x.truth.pitch_deg));
    }
  });
  const double pct = 100.0 * static_cast<double>(f.ahrs_attitude_valid) / static_cast<double>(f.samples);
  std::printf("vibration 0.3 g at 40/80 Hz + light turbulence: aligned after %.1f s, AHRS attitude valid %.2f %% "
              "after, max roll error %.3f, pitch %.3f deg\n",
              first_aligned_s, pct, f.bank_error_max, f.pitch_error_max);
  ASSERT_GT(first_aligned_s, 0.0);
  EXPECT_GE(pct, 99.0);
  EXPECT_LE(f.bank_error_max, 1.0);
  EXPECT_LE(f.pitch_error_max, 1.0);
}

TEST(AhrsFlight, Table1SensorsAtEveryDipInBothHemispheresHeadingValid98PercentAfterTheFirstHold) {
  std::printf("%8s %12s %12s %12s\n", "dip", "first valid", "valid %", "rms err deg");
  for (double dip : {0.0, 30.0, 60.0, 64.0, 75.0, -30.0, -60.0, -75.0}) {
    NodeConfig config;
    config.gyro.present = true;
    config.sim.dip_deg = dip;
    sim::ProfileOptions p;
    p.kind = sim::ProfileKind::kCruise;
    p.gust_g = 0.0;
    p.speed_change_kt = 0.0;
    p.heading_deg = 123.0;
    FlightStats f;
    double first_valid_s = -1.0, err_sq = 0.0;
    sim::fly(config, p, 60.0, [&](const sim::FlightSample& x) {
      const AttitudeSolution& s = x.solution;
      if (s.heading_valid && first_valid_s < 0) first_valid_s = to_seconds(s.time_ns);
      if (first_valid_s < 0) return;
      ++f.after_first_valid;
      if (s.heading_valid) {
        ++f.valid_after_first_valid;
        const double e = wrap_180(s.heading_mag_deg - x.truth_heading_mag_deg);
        err_sq += e * e;
      }
    });
    const double pct = 100.0 * static_cast<double>(f.valid_after_first_valid) / static_cast<double>(f.after_first_valid);
    const double rms = std::sqrt(err_sq / static_cast<double>(std::max(1L, f.valid_after_first_valid)));
    std::printf("%8.1f %12.2f %12.2f %12.3f\n", dip, first_valid_s, pct, rms);
    ASSERT_GT(first_valid_s, 0.0) << "dip " << dip;
    EXPECT_LT(first_valid_s, 20.0) << "dip " << dip;
    EXPECT_GE(pct, 98.0) << "dip " << dip;
    EXPECT_LT(rms, 1.0) << "dip " << dip;
  }
}

TEST(AhrsFlight, GyroBiasOf1DegPerSecondAtStartUpAttitudeWithin1DegAfter60SOfStraightFlight) {
  for (AhrsFilterKind filter : {AhrsFilterKind::kMekf}) {
    NodeConfig config;
    config.gyro.present = true;
    config.ahrs.filter = filter;
    config.sim.gyro_bias_dps = {1.0, 1.0, 1.0};
    sim::ProfileOptions p;
    p.kind = sim::ProfileKind::kCruise;
    p.gust_g = 0.0;
    p.speed_change_kt = 0.0;
    double worst_after_60 = 0.0, worst_valid = 0.0;
    Eigen::Vector3d bias_estimate;
    sim::fly(config, p, 70.0, [&](const sim::FlightSample& x) {
      const AttitudeSolution& s = x.solution;
      const double err = std::max(std::abs(wrap_180(s.roll_deg - x.truth.roll_deg)), std::abs(s.pitch_deg - x.truth.pitch_deg));
      if (to_seconds(s.time_ns) >= 60.0) {
        ASSERT_TRUE(s.attitude_valid && (s.flags & flag::kAhrs));
        worst_after_60 = std::max(worst_after_60, err);
        bias_estimate = s.gyro_bias_dps;
      }
      if (s.attitude_valid && (s.flags & flag::kAhrs)) worst_valid = std::max(worst_valid, err);
    });
    std::printf("1 deg/s gyro bias: attitude error after 60 s %.3f deg (worst while AHRS-valid %.3f), bias estimate "
                "%.3f %.3f %.3f deg/s\n",
                worst_after_60, worst_valid, bias_estimate.x(), bias_estimate.y(), bias_estimate.z());
    EXPECT_LE(worst_after_60, 1.0);
    EXPECT_LE(worst_valid, 1.0) << "never valid and wrong";
  }
}

TEST(AhrsFlight, TheTakeOffRunDoesNotPitchTheAttitudeUp) {
  NodeConfig config;
  config.gyro.present = true;
  config.sim.vibration_g = 0.1;
  sim::ProfileOptions p;
  p.kind = sim::ProfileKind::kTakeoff;
  p.speed_kt = 60.0;
  p.straight_s = 30.0;  // run-up: aligned at rest
  double ahrs_pitch_error = 0.0, compass_pitch_error = 0.0;
  sim::fly(config, p, 80.0, [&](const sim::FlightSample& x) {
    const AttitudeSolution& s = x.solution;
    if (to_seconds(s.time_ns) < 25.0) return;
    ASSERT_TRUE(s.attitude_valid && (s.flags & flag::kAhrs)) << to_seconds(s.time_ns);
    ahrs_pitch_error = std::max(ahrs_pitch_error, std::abs(s.pitch_deg - x.truth.pitch_deg));
    const double accel_pitch = rad_to_deg(heading_math::tilt_from_specific_force(s.acc_g).pitch_rad);
    compass_pitch_error = std::max(compass_pitch_error, std::abs(accel_pitch - x.truth.pitch_deg));
  });
  std::printf("take-off run at 0.25 g: AHRS pitch error %.2f deg, accelerometer tilt %.2f deg\n", ahrs_pitch_error,
              compass_pitch_error);
  EXPECT_GT(compass_pitch_error, 10.0);  // the run really fools an accelerometer
  EXPECT_LE(ahrs_pitch_error, 1.0);
}

TEST(AhrsFlight, ASlippingTurnAndAClimbAndDescentKeepTheAttitudeWithin1Deg) {
  for (sim::ProfileKind kind : {sim::ProfileKind::kTurn, sim::ProfileKind::kClimb}) {
    NodeConfig config;
    config.gyro.present = true;
    sim::ProfileOptions p = turn_360(100.0);
    p.kind = kind;
    p.slip_fraction = 0.3;
    double worst = 0.0;
    sim::fly(config, p, 200.0, [&](const sim::FlightSample& x) {
      const AttitudeSolution& s = x.solution;
      if (to_seconds(s.time_ns) < 30.0) return;
      ASSERT_TRUE(s.attitude_valid && (s.flags & flag::kAhrs));
      worst = std::max({worst, std::abs(wrap_180(s.roll_deg - x.truth.roll_deg)), std::abs(s.pitch_deg - x.truth.pitch_deg)});
    });
    std::printf("%s: worst attitude error %.3f deg\n", sim::profile_name(kind), worst);
    EXPECT_LE(worst, 1.0) << sim::profile_name(kind);
  }
}

// ---- Issue 10 deliverable 1: the gyro recorded in sensors.csv, through the real binary ---------

// simulate --gyro writes the rates; replay feeds them to the AHRS. In a standard-rate turn, where
// the compass-only attitude is invalid (the accelerometer reads level in the bank), the replayed
// AHRS must agree with the node flying the same flight live and keep pitch and roll on the truth.
TEST(AhrsReplay, AGyroRecordingReplaysTheLiveNodesAhrsThroughAStandardRateTurn) {
  using strapdown::testing::FlightRecord;
  using strapdown::testing::Row;
  using strapdown::testing::TempDir;
  const sim::ProfileOptions p = turn_360(100.0);
  const sim::TurnTimeline tl = *sim::Trajectory(p).turn_timeline();
  const double duration_s = tl.roll_out_end_s + 10.0;

  // Live: the node on the simulated sensor head, as `strapdown run --sensors sim:turn --gyro` flies it.
  NodeConfig config;
  config.gyro.present = true;
  std::vector<AttitudeSolution> live;
  sim::fly(config, p, duration_s, [&](const sim::FlightSample& x) { live.push_back(x.solution); });

  TempDir dir;
  char args[320];
  std::snprintf(args, sizeof args,
                "--profile turn --gyro --speed-kt %.17g --turn-rate-deg-s %.17g --roll-rate-deg-s %.17g "
                "--straight-s %.17g --turn-s %.17g --duration %.17g --rate 100 --quiet",
                p.speed_kt, p.turn_rate_deg_s, p.roll_rate_deg_s, p.straight_s, p.turn_s, duration_s);
  const FlightRecord r = strapdown::testing::simulate_and_replay(dir, args, "--quiet");
  const std::vector<std::string> modes = strapdown::testing::read_text_column(dir.file("solution.csv"), "heading_mode");
  ASSERT_EQ(r.solution.size(), live.size());
  ASSERT_EQ(modes.size(), live.size());

  // The same recording without its gyro columns: compass-only, as before the columns existed.
  strapdown::testing::copy_without_last_columns(dir.file("sensors.csv"), dir.file("compass.csv"), 3);
  ASSERT_EQ(strapdown::testing::run_strapdown("replay --quiet --input " + dir.file("compass.csv") + " --output " +
                                              dir.file("compass-solution.csv")), 0);
  const std::vector<Row> compass = strapdown::testing::read_csv(dir.file("compass-solution.csv"));
  ASSERT_EQ(compass.size(), live.size());

  long in_turn = 0, ahrs_valid = 0, compass_attitude_valid = 0, bad_mode = 0;
  double truth_error_max = 0.0, live_difference_max = 0.0;
  for (std::size_t i = 0; i < live.size(); ++i) {
    const Row& s = r.solution[i];
    const Row& t = r.truth[i];
    const double time_s = s.at("time_s");
    ASSERT_EQ(from_seconds(time_s), live[i].time_ns) << i;
    if (time_s < tl.roll_in_start_s - 5.0) continue;  // aligned and slaved well before the turn
    if (modes[i] != "slaved" && modes[i] != "free") ++bad_mode;
    live_difference_max = std::max({live_difference_max, std::abs(wrap_180(s.at("roll_deg") - live[i].roll_deg)),
                                    std::abs(s.at("pitch_deg") - live[i].pitch_deg),
                                    std::abs(wrap_180(s.at("heading_mag_deg") - live[i].heading_mag_deg))});
    if (time_s < tl.roll_in_start_s || time_s > tl.roll_out_end_s) continue;
    ++in_turn;
    if (s.at("attitude_valid") != 0 && (static_cast<FlagWord>(s.at("flags")) & flag::kAhrs)) ++ahrs_valid;
    if (compass[i].at("attitude_valid") != 0) ++compass_attitude_valid;
    truth_error_max = std::max({truth_error_max, std::abs(wrap_180(s.at("roll_deg") - t.at("roll_deg"))),
                                std::abs(s.at("pitch_deg") - t.at("pitch_deg"))});
  }
  std::printf("replayed gyro recording, 100 kt standard-rate turn (bank %.1f deg): %ld samples in the turn, AHRS "
              "valid %ld, compass-only attitude valid %ld; worst pitch/roll error %.3f deg; worst difference from "
              "the live node %.2e deg\n",
              tl.bank_deg, in_turn, ahrs_valid, compass_attitude_valid, truth_error_max, live_difference_max);
  ASSERT_GT(in_turn, 10000);
  EXPECT_LT(compass_attitude_valid, in_turn / 10) << "a turn in which the compass alone would do proves nothing";
  EXPECT_EQ(bad_mode, 0) << "heading_mode other than slaved/free";
  EXPECT_EQ(ahrs_valid, in_turn);
  // The recording loses nothing: replayed, the node computes what it computed live (the digits of
  // solution.csv aside). How close that is to the truth is the AHRS's own figure, the issue-10
  // target of AhrsFlight above (1 deg; this turn with Table 1 sensors: 0.91 deg, mid-turn, while
  // the heading runs free).
  EXPECT_LE(live_difference_max, 1e-6);
  EXPECT_LE(truth_error_max, 1.0);
}

// ---- Attitude that is never valid and wrong: roll-ins, short straight legs, a bias gone wrong ---

namespace {

// Every AHRS-valid sample of a flight within the limit: the worst error on valid samples, and the
// share of samples valid (from `from_s`).
struct ValidityAudit {
  long samples = 0, attitude_valid = 0;
  double worst_attitude_error_deg = 0.0;
};

// A node with the simulated gyro at this rate and dip; with `mems`, the sensor errors of
// `simulate --sensor-errors mems`.
NodeConfig gyro_flight_config(double rate_Hz, double dip_deg, bool mems) {
  NodeConfig config;
  config.gyro.present = true;
  config.frame.rate_Hz = rate_Hz;
  config.sim.dip_deg = dip_deg;
  if (mems) {
    config.sim.mag_noise_G = 0.007;
    config.sim.acc_noise_g = 0.003;
    config.sim.gyro_bias_dps = {0.5, -0.4, 0.3};
    config.sim.gyro_scale_error = 0.005;
    config.sim.gyro_misalignment_deg = 0.2;
  }
  return config;
}

ValidityAudit audit_turn(const NodeConfig& config, const sim::ProfileOptions& p, double from_s, double end_s) {
  ValidityAudit a;
  sim::fly(config, p, end_s, [&](const sim::FlightSample& x) {
    const AttitudeSolution& s = x.solution;
    if (to_seconds(s.time_ns) < from_s) return;
    ++a.samples;
    if (!s.attitude_valid) return;
    ++a.attitude_valid;
    a.worst_attitude_error_deg = std::max({a.worst_attitude_error_deg, std::abs(wrap_180(s.roll_deg - x.truth.roll_deg)),
                                           std::abs(s.pitch_deg - x.truth.pitch_deg)});
  });
  return a;
}

}  // namespace

// In a roll-in the accelerometer reads the growing bank as level at once, and the rate about the
// vertical says "turn" only as the bank builds up: gravity accepted meanwhile pulled the bank by
// 0.5 deg in the first second and left 2 deg of pitch and roll error by the end of the turn
// (measured before the roll-rate weight). With only 20 s of straight flight before the turn (the
// simulator's default), at roll rates from gentle to brisk, speeds 60-160 kt, 10 to 400 Hz:
TEST(AhrsFlight, RollInsFromAShortStraightLegKeepBankAndPitchWithin1DegAtAnyRollRateAndSampleRate) {
  struct Case {
    double kt, turn_dps, roll_dps, rate_Hz, dip_deg;
    bool mems;
  };
  std::printf("%6s %6s %6s %7s %6s %5s %10s %10s\n", "kt", "turn", "roll", "rate", "dip", "mems", "valid %", "worst deg");
  for (const Case& c : {Case{100, 3, 5, 100, 60, false}, Case{100, 3, 2, 100, 60, false}, Case{100, 3, 15, 100, 60, false},
                        Case{60, 1.5, 5, 100, 60, false}, Case{160, 6, 5, 100, 75, false}, Case{100, -3, 5, 285.7, -66, true},
                        Case{100, 3, 5, 400, 60, true}, Case{100, 3, 5, 10, 60, false}}) {
    const NodeConfig config = gyro_flight_config(c.rate_Hz, c.dip_deg, c.mems);
    sim::ProfileOptions p;
    p.kind = sim::ProfileKind::kTurn;
    p.speed_kt = c.kt;
    p.turn_rate_deg_s = c.turn_dps;
    p.roll_rate_deg_s = c.roll_dps;
    p.straight_s = 20.0;
    p.turn_s = 60.0;
    const ValidityAudit a = audit_turn(config, p, 15.0, 130.0);
    const double pct = 100.0 * static_cast<double>(a.attitude_valid) / static_cast<double>(a.samples);
    std::printf("%6.0f %6.1f %6.1f %7.1f %6.0f %5d %10.2f %10.3f\n", c.kt, c.turn_dps, c.roll_dps, c.rate_Hz, c.dip_deg,
                c.mems, pct, a.worst_attitude_error_deg);
    EXPECT_EQ(a.attitude_valid, a.samples) << c.kt << " kt, roll " << c.roll_dps << " deg/s, " << c.rate_Hz << " Hz";
    EXPECT_LE(a.worst_attitude_error_deg, 1.0) << c.kt << " kt, roll " << c.roll_dps << " deg/s, " << c.rate_Hz << " Hz";
  }
}

// A turn begun 5 s after start-up is flown while the filter is still aligning, without gravity
// for a minute: the alignment then finished on a broken linearisation with the vertical bias
// 2.5 deg/s wrong, and the attitude, valid, drifted to 22 deg off (measured before the fix). Now
// it starts over after the roll-out; and in light turbulence with engine vibration (where the
// compass chain's gates come and go) too. Whatever the AHRS calls valid is right. (While it
// aligns, the compass chain's own attitude is published, with its documented roll-in limit: the
// first ~0.5 s of a roll-in, up to ~2.5 deg of bank, pass before its turn gate closes.)
// Calibrated too: the field drift then measures the vertical bias within seconds, and the turn
// must be seen as one while aligning (measured before that: rough, 4.4 deg off while valid).
TEST(AhrsFlight, ATurnFlownWhileAligningIsNeverShownAsAValidWrongAttitude) {
  struct StoredIdentityCalibration final : CalibrationSource {
    StoredIdentityCalibration() { table.calibrated = true; }
    const Calibration& active() const override { return table; }
    Calibration table;
  } stored_identity;
  for (const bool calibrated : {false, true})
  for (const bool rough : {false, true}) {
    NodeConfig config;
    config.gyro.present = true;
    sim::ProfileOptions p;
    p.kind = sim::ProfileKind::kTurn;
    p.straight_s = rough ? 20.0 : 5.0;
    p.turn_s = 60.0;
    if (rough) {
      p.turbulence = sim::Turbulence::kLight;
      config.sim.vibration_g = 0.3;
      config.sim.vibration_dps = 2.0;
    }
    long valid_after_turn = 0;
    double worst_ahrs = 0.0, worst_compass = 0.0;
    const sim::TurnTimeline tl = *sim::Trajectory(p).turn_timeline();
    sim::fly(
        config, p, tl.roll_out_end_s + 90.0,
        [&](const sim::FlightSample& x) {
          const AttitudeSolution& s = x.solution;
          if (!s.attitude_valid) return;
          const double error =
              std::max(std::abs(wrap_180(s.roll_deg - x.truth.roll_deg)), std::abs(s.pitch_deg - x.truth.pitch_deg));
          double& worst = (s.flags & flag::kAhrs) ? worst_ahrs : worst_compass;
          worst = std::max(worst, error);
          if (to_seconds(s.time_ns) > tl.roll_out_end_s && (s.flags & flag::kAhrs)) ++valid_after_turn;
        },
        [](sim::SimSensorPort&, double) {}, nullptr, calibrated ? &stored_identity : nullptr);
    std::printf("turn %s%.0f s after start%s: worst error on AHRS-valid samples %.3f deg (compass chain's %.3f), AHRS "
                "valid after the roll-out %ld samples\n",
                rough ? "in light turbulence + 0.3 g vibration, " : "", p.straight_s, calibrated ? ", calibrated" : "",
                worst_ahrs, worst_compass, valid_after_turn);
    EXPECT_LE(worst_ahrs, 1.0) << (rough ? "rough" : "smooth") << (calibrated ? ", calibrated" : "");
    EXPECT_LE(worst_compass, 2.6) << (rough ? "rough" : "smooth");
    EXPECT_GT(valid_after_turn, 1000) << "aligned again after the roll-out";
  }
}

// A bias estimate wrong by degrees per second reads as a turn: gravity stays out (w_turn = 0), the
// heading runs free, and nothing in the filter can notice. The magnetometer can: the gyro carries
// the field measured early in a window onto where it is measured later. A step of 2.5 deg/s in
// the gyro's z bias after alignment (the filter does not know it) is caught and the filter
// realigns; the same flight without the step is not disturbed.
TEST(Ahrs, AGyroBiasTheFilterGotWrongIsCaughtByTheMagnetometerAndTheFilterRealigns) {
  for (const double step_dps : {0.0, 2.5}) {
    AlignedAhrs a;
    Ahrs& ahrs = a.ahrs;
    AttitudeSolution& s = a.s;
    double t = a.t_s;
    ASSERT_TRUE(ahrs.attitude_aligned());
    double caught_after_s = -1.0;
    for (const double start = t; t < start + 20.0; t += 0.01) {
      s = level_solution(t, {0, 0, step_dps});  // the body does not turn: the field stays put
      ahrs.process(s);
      if (caught_after_s < 0 && (s.flags & flag::kAhrsAligning)) caught_after_s = t - start;
    }
    if (step_dps == 0.0) {
      EXPECT_EQ(ahrs.counters().gyro_field_disagreements, 0u);
      EXPECT_LT(caught_after_s, 0.0);
    } else {
      std::printf("z bias step of %.1f deg/s: caught and realigning after %.2f s\n", step_dps, caught_after_s);
      EXPECT_GE(ahrs.counters().gyro_field_disagreements, 1u);
      EXPECT_GT(caught_after_s, 0.0);
      EXPECT_LE(caught_after_s, 19.0);  // two 6 s windows in a row, the first may have begun before the step
    }
  }
}

// A bias the filter got wrong where the magnetometer cannot say (here: its field flagged
// disturbed) and the roll rate it makes keeps gravity out (above 1 deg/s the roll-rate weight is
// 0): the attitude runs away on the gyro. The averaged accelerometer, 10 deg across the lateral
// axis from the filter's level (over 10 s) with no turn seen, restarts the alignment; without a bias the
// check stays quiet. (Measured on a flight: an uncalibrated MEMS head in a gusty cruise, valid
// and 32 deg off before.)
TEST(Ahrs, AFilterThatLeftTheAveragedLevelStartsAgain) {
  for (const double step_dps : {0.0, 1.5}) {
    AlignedAhrs a;
    Ahrs& ahrs = a.ahrs;
    AttitudeSolution& s = a.s;
    double t = a.t_s;
    ASSERT_TRUE(ahrs.attitude_aligned());
    double worst_valid_roll_deg = 0.0;
    for (const double start = t; t < start + 40.0; t += 0.01) {
      s = level_solution(t, {step_dps, 0, 0});  // the body does not roll
      s.flags |= flag::kMagDisturbance;         // the field says nothing
      ahrs.process(s);
      if (s.attitude_valid) worst_valid_roll_deg = std::max(worst_valid_roll_deg, std::abs(s.roll_deg));
    }
    std::printf("x bias step %.1f deg/s, field unusable: %u restarts on the averaged level, worst valid roll %.2f deg\n",
                step_dps, ahrs.counters().level_disagreements, worst_valid_roll_deg);
    if (step_dps == 0.0) {
      EXPECT_EQ(ahrs.counters().level_disagreements, 0u);
      EXPECT_LT(worst_valid_roll_deg, 0.1);
    } else {
      EXPECT_GE(ahrs.counters().level_disagreements, 1u);
      // Caught at 10 deg on the 10 s average, which lags a 1.5 deg/s runaway by 15 deg; without the
      // check it ran on to 60 deg, valid.
      EXPECT_LT(worst_valid_roll_deg, 25.0);
    }
  }
}

// The other reason the field and the gyro can disagree: the field itself stepped (a load switched
// on near the sensor, uncalibrated so nothing flags it). The step lands in one window; the field
// then stays put in the body and the next window agrees. The gyro's attitude is kept.
TEST(Ahrs, AStepInTheFieldIsNotTakenForAWrongGyroBias) {
  NodeConfig config;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  AttitudeSolution s;
  double t = align_level(ahrs, s);
  ASSERT_TRUE(ahrs.attitude_aligned());
  for (const double start = t; t < start + 40.0; t += 0.01) {
    s = level_solution(t, {0, 0, 0});
    if (t > start + 3.0) s.mag_cal_G += Eigen::Vector3d(0.15, 0.0, 0.0);  // 150 mG, body-fixed
    ahrs.process(s);
    ASSERT_TRUE(ahrs.attitude_aligned()) << t - start;
    ASSERT_TRUE(s.attitude_valid && (s.flags & flag::kAhrs)) << t - start;
  }
  EXPECT_EQ(ahrs.counters().gyro_field_disagreements, 0u);
}

// ---- The gyro bias seen by a calibrated magnetometer ------------------------------------------

namespace {
// The simulated head has no iron: its calibration is the identity, but a stored one.
struct StoredIdentity final : CalibrationSource {
  StoredIdentity() { table.calibrated = true; }
  const Calibration& active() const override { return table; }
  Calibration table;
};

struct CruiseAudit {
  long samples = 0, attitude_valid = 0, heading_valid = 0;
  double worst_attitude_deg = 0.0, worst_heading_deg = 0.0;
};

CruiseAudit audit_calibrated(const NodeConfig& config, const sim::ProfileOptions& p, double from_s, double end_s,
                             const CalibrationSource* calibration) {
  CruiseAudit a;
  sim::fly(
      config, p, end_s,
      [&](const sim::FlightSample& x) {
        const AttitudeSolution& s = x.solution;
        if (to_seconds(s.time_ns) < from_s) return;
        ++a.samples;
        if (s.attitude_valid) {
          ++a.attitude_valid;
          a.worst_attitude_deg = std::max({a.worst_attitude_deg, std::abs(wrap_180(s.roll_deg - x.truth.roll_deg)),
                                           std::abs(s.pitch_deg - x.truth.pitch_deg)});
        }
        if (s.heading_valid) {
          ++a.heading_valid;
          a.worst_heading_deg =
              std::max(a.worst_heading_deg, std::abs(wrap_180(s.heading_mag_deg - x.truth_heading_mag_deg)));
        }
      },
      [](sim::SimSensorPort&, double) {}, nullptr, calibration);
  return a;
}
}  // namespace

// Speed changes of +/-10 kt over 40 s (0.08 g along the axis: 4.7 deg of pitch to the
// accelerometer) with gusts, flown from start-up. From gravity alone the filter learned the
// acceleration as a pitch bias while aligning: measured before the field-drift update, a valid
// attitude up to 9.9 deg off and a valid free heading 20 deg off. A calibrated magnetometer sees
// that the body does not rotate; what is left is the accelerometer's share of the tilt.
TEST(AhrsFlight, SpeedChangesAreNotLearnedAsABiasWhenTheMagnetometerIsCalibrated) {
  NodeConfig config;
  config.gyro.present = true;
  sim::ProfileOptions p;
  p.kind = sim::ProfileKind::kCruise;
  const StoredIdentity calibrated;
  const CruiseAudit with = audit_calibrated(config, p, 20.0, 200.0, &calibrated);
  const CruiseAudit without = audit_calibrated(config, p, 20.0, 200.0, nullptr);
  std::printf("cruise, speed changes +/-10 kt: calibrated attitude valid %.1f %% worst %.2f deg, heading valid %.1f %% "
              "worst %.2f deg; uncalibrated attitude worst %.2f deg, heading worst %.2f deg\n",
              100.0 * with.attitude_valid / with.samples, with.worst_attitude_deg,
              100.0 * with.heading_valid / with.samples, with.worst_heading_deg, without.worst_attitude_deg,
              without.worst_heading_deg);
  // The accelerometer's own apparent tilt at the peak acceleration: the filter may follow part of
  // it (nothing without airspeed tells it apart) but must not amplify it, as the learned bias did.
  const double peak_along_g = p.speed_change_kt * 0.514444 * (2.0 * std::numbers::pi / p.speed_change_period_s) / 9.80665;
  const double accelerometer_tilt_deg = rad_to_deg(std::atan(peak_along_g));
  // The profile's 0.15 g gusts are measured as noise of the gravity observation (the adaptive
  // gravity noise): the alignment waits longer and long gust spells pass the tilt sigma limit, so
  // valid on 77 % (attitude) and 67 % (heading) of the samples, where trusting the nominal noise
  // gave 94 % and 78 % -- at 2.55 deg of attitude error, now 1.2 deg (measured).
  ASSERT_GT(with.attitude_valid, with.samples * 7 / 10);
  ASSERT_GT(with.heading_valid, with.samples * 6 / 10);
  EXPECT_LE(with.worst_heading_deg, 2.0);  // the AHRS heading target
  EXPECT_LT(with.worst_attitude_deg, accelerometer_tilt_deg) << accelerometer_tilt_deg;
  // Uncalibrated the field's update waits for the alignment, and the alignment's own error from
  // the speed change was 11.7 deg with the nominal gravity noise (a known limit then); with the
  // noise measured it stays under the accelerometer's own apparent tilt too ...
  EXPECT_LT(without.worst_attitude_deg, accelerometer_tilt_deg) << accelerometer_tilt_deg;
  // ... and the free heading, 19.9 deg off and valid before the field measured the bias learned
  // from the acceleration, is not shown valid and wrong.
  EXPECT_LT(without.worst_heading_deg, 12.0);
}

// Calibrated, the update runs through turns too (its allowance grows with the rotation): the
// issue-10 turn targets still hold -- bank and pitch within 1 deg, heading within 2 deg.
TEST(AhrsFlight, TheFieldDriftUpdateKeepsTheTurnTargets) {
  const StoredIdentity calibrated;
  std::printf("%6s %6s %7s %6s %5s %10s %10s %10s\n", "kt", "turn", "rate", "dip", "mems", "valid %", "att deg", "hdg deg");
  struct Case {
    double kt, turn_dps, rate_Hz, dip_deg;
    bool mems;
  };
  for (const Case& c : {Case{60, 3, 100, 60, false}, Case{100, 3, 100, 60, false}, Case{160, 3, 100, 75, false},
                        Case{100, -3, 100, -64, false}, Case{100, 3, 285.7, 60, true}}) {
    const NodeConfig config = gyro_flight_config(c.rate_Hz, c.dip_deg, c.mems);
    const sim::ProfileOptions p = turn_360(c.kt);
    sim::ProfileOptions q = p;
    q.turn_rate_deg_s = c.turn_dps;
    const sim::TurnTimeline tl = *sim::Trajectory(q).turn_timeline();
    const CruiseAudit a = audit_calibrated(config, q, 30.0, tl.roll_out_end_s + 10.0, &calibrated);
    std::printf("%6.0f %6.1f %7.1f %6.0f %5d %10.2f %10.3f %10.3f\n", c.kt, c.turn_dps, c.rate_Hz, c.dip_deg, c.mems,
                100.0 * a.attitude_valid / a.samples, a.worst_attitude_deg, a.worst_heading_deg);
    EXPECT_EQ(a.attitude_valid, a.samples);
    EXPECT_LE(a.worst_attitude_deg, 1.0);
    EXPECT_LE(a.worst_heading_deg, 2.0);
  }
}

// Uncalibrated hard iron deviates the compass by heading. Through a standard-rate turn the gyro
// carries the heading; after the roll-out the compass is 30 deg elsewhere (measured with 137 mG
// at dip 67). Slaving to it pulled the bank 3.6 deg through the filter's correlations and
// published the heading valid 31 deg off. The compass that leaves the gyro-carried heading by more
// than the gyro can have drifted is not slaved to, and without a calibration the heading is
// invalid while it disagrees. (Before the turn the deviation is invisible: nothing to compare.)
TEST(AhrsFlight, ACompassThatLeavesTheGyroCarriedHeadingAfterATurnIsNotSlavedToAndUncalibratedNotValid) {
  NodeConfig config;
  config.gyro.present = true;
  config.sim.hard_iron_G = {0.100, -0.080, 0.050};
  sim::ProfileOptions p;
  p.kind = sim::ProfileKind::kTurn;
  const sim::TurnTimeline tl = *sim::Trajectory(p).turn_timeline();
  const double end_s = tl.roll_out_end_s + 40.0;
  long after = 0, heading_valid_after = 0;
  double worst_attitude_deg = 0.0;
  sim::fly(config, p, end_s, [&](const sim::FlightSample& x) {
    const AttitudeSolution& s = x.solution;
    const double t = to_seconds(s.time_ns);
    if (t < 20.0) return;
    if (s.attitude_valid) {
      worst_attitude_deg = std::max({worst_attitude_deg, std::abs(wrap_180(s.roll_deg - x.truth.roll_deg)),
                                     std::abs(s.pitch_deg - x.truth.pitch_deg)});
    }
    if (t > tl.roll_out_end_s + 5.0) {  // the hold after the roll-out, then the 1 s low-pass
      ++after;
      if (s.heading_valid) ++heading_valid_after;
    }
  });
  std::printf("hard iron 137 mG uncalibrated, standard-rate turn: worst attitude %.2f deg, heading valid after the "
              "roll-out %ld of %ld\n",
              worst_attitude_deg, heading_valid_after, after);
  ASSERT_GT(after, 0);
  EXPECT_LE(worst_attitude_deg, 1.0);
  EXPECT_EQ(heading_valid_after, 0);
}

// Gentle turns held for minutes: at 160 kt 1 deg/s banks 8.3 deg, at 60 kt 1.5 deg/s banks 4.7
// deg, and the accelerometer reads either bank as level. Below the 1 s turn tolerance gravity was
// accepted at part weight and pulled the bank 10 deg off over two minutes (aligned before the
// turn); a turn entered 5 s after start-up was aligned through, the turn learned as a bias, and
// the attitude published valid 22 deg off and the heading 135 deg off (measured). A turn the gyro
// and the compass both see over 10 s keeps gravity out, and while aligning the compass-only
// solution is invalid through it. A 0.5 deg/s turn at 90-160 kt (bank 2.3-4.2 deg) is below
// both, and was partly levelled (2.9-5.1 deg of bank and up to 12.9 deg of heading off, valid):
// across the path -- where a turn's centripetal acceleration lies -- gravity is kept out once the
// 10 s rate at ahrs.max_airspeed_kt could tilt it by 1 deg, and the heading is not slaved then.
TEST(AhrsFlight, GentleTurnsHeldForMinutesAreNotLevelledByTheAccelerometer) {
  struct Case {
    double kt, turn_dps, straight_s, rate_Hz, dip_deg;
    bool mems;
  };
  std::printf("%6s %6s %9s %7s %6s %5s %10s %10s %10s\n", "kt", "turn", "straight", "rate", "dip", "mems", "valid %",
              "att deg", "hdg deg");
  for (const Case& c : {Case{160, -1, 20, 400, -50, true}, Case{60, 1.5, 5, 100, -75, true}, Case{120, 1, 40, 100, 67, false},
                        Case{160, 1, 40, 100, 67, false}, Case{90, 0.5, 40, 100, 65, true}, Case{140, 0.5, 40, 100, 65, true},
                        Case{160, -0.5, 40, 285.7, -65, true}, Case{60, -0.5, 40, 100, 70, false}}) {
    const NodeConfig config = gyro_flight_config(c.rate_Hz, c.dip_deg, c.mems);
    sim::ProfileOptions p;
    p.kind = sim::ProfileKind::kTurn;
    p.speed_kt = c.kt;
    p.turn_rate_deg_s = c.turn_dps;
    p.straight_s = c.straight_s;
    p.turn_s = 120.0;
    p.roll_rate_deg_s = 5.0;
    const sim::TurnTimeline tl = *sim::Trajectory(p).turn_timeline();
    const CruiseAudit a = audit_calibrated(config, p, 5.0, tl.roll_out_end_s + 30.0, nullptr);
    std::printf("%6.0f %6.1f %9.0f %7.1f %6.0f %5d %10.2f %10.3f %10.3f\n", c.kt, c.turn_dps, c.straight_s, c.rate_Hz,
                c.dip_deg, c.mems, 100.0 * a.attitude_valid / a.samples, a.worst_attitude_deg, a.worst_heading_deg);
    ASSERT_GT(a.attitude_valid, 0);
    if (c.straight_s >= 20.0) {  // aligned before the turn: the AHRS turn targets
      EXPECT_LE(a.worst_attitude_deg, 1.0) << c.kt << " kt, " << c.turn_dps << " deg/s";
      EXPECT_LE(a.worst_heading_deg, 2.0) << c.kt << " kt, " << c.turn_dps << " deg/s";
    } else {
      // Entered 5 s after start-up: nothing valid through the turn; what is valid (the straight
      // flight before and after it, compass-only until aligned) within 2 deg (measured 1.55 deg,
      // the compass chain's first seconds of the roll-in; 23 deg before).
      EXPECT_LE(a.worst_attitude_deg, 2.0) << c.kt << " kt, " << c.turn_dps << " deg/s";
      EXPECT_LE(a.worst_heading_deg, 3.0) << c.kt << " kt, " << c.turn_dps << " deg/s";
    }
  }
}

// A gentle turn at cruise speed banks a few degrees, and the accelerometer reads that bank as
// level: without the airspeed the filter can only weigh gravity down by the turn rate, and at
// 0.5 deg/s and 140 kt (bank 3.7 deg) it was pulled 4.5 deg off (measured; the README's known
// limit). With the true airspeed the centripetal acceleration (w - b) x v is taken out -- and
// since that correction goes through the bias estimate, the gravity observation observes the bias
// too (H_b = -[v/g x] / |f|). Measured before that term: a configured airspeed made the same turn
// 12.7 deg off uncalibrated and 51.6 deg calibrated, valid. The correction starts once aligned:
// before, the vertical bias is unknown, and V times it is a tilt the filter cannot tell apart.
TEST(AhrsFlight, AKnownAirspeedKeepsTheBankOfAGentleTurnThatTheAccelerometerAloneLevels) {
  struct Case {
    double kt, turn_dps, rate_Hz, dip_deg;
    bool mems;
  };
  std::printf("%6s %6s %7s %6s %5s %12s %12s %12s\n", "kt", "turn", "rate", "dip", "mems", "att no TAS", "att TAS",
              "hdg TAS");
  for (const Case& c : {Case{140, 0.5, 100, 60, false}, Case{90, -0.5, 100, 60, false}, Case{160, 1, 400, -67, true},
                        Case{120, -3, 285.7, 67, true}}) {
    NodeConfig config = gyro_flight_config(c.rate_Hz, c.dip_deg, c.mems);
    sim::ProfileOptions p;
    p.kind = sim::ProfileKind::kTurn;
    p.speed_kt = c.kt;
    p.turn_rate_deg_s = c.turn_dps;
    p.straight_s = 40.0;
    p.turn_s = 120.0;
    p.roll_rate_deg_s = 5.0;
    const sim::TurnTimeline tl = *sim::Trajectory(p).turn_timeline();
    const CruiseAudit without = audit_calibrated(config, p, 20.0, tl.roll_out_end_s + 30.0, nullptr);
    config.ahrs.airspeed_kt = c.kt;
    const CruiseAudit with = audit_calibrated(config, p, 20.0, tl.roll_out_end_s + 30.0, nullptr);
    std::printf("%6.0f %6.1f %7.1f %6.0f %5d %12.3f %12.3f %12.3f\n", c.kt, c.turn_dps, c.rate_Hz, c.dip_deg, c.mems,
                without.worst_attitude_deg, with.worst_attitude_deg, with.worst_heading_deg);
    EXPECT_EQ(with.attitude_valid, with.samples) << c.kt << " kt, " << c.turn_dps << " deg/s";
    EXPECT_EQ(with.heading_valid, with.samples) << c.kt << " kt, " << c.turn_dps << " deg/s";
    EXPECT_LE(with.worst_attitude_deg, 1.0) << c.kt << " kt, " << c.turn_dps << " deg/s";
    EXPECT_LE(with.worst_heading_deg, 2.0) << c.kt << " kt, " << c.turn_dps << " deg/s";
  }
}

// The airspeed in rough air: light turbulence (attitude upsets with the banked lift's sideways
// pull, gust yaw) and 0.3 g of engine vibration, straight and level at 100 kt, and a gentle turn
// in the same air, uncalibrated. Measured with the correction on the whole rate of each sample and
// gravity at full weight: 2.8 deg of attitude and 34 deg of heading off in the straight flight,
// 2.9 and 40 deg in the turn, all valid (without an airspeed 0.37 / 0.60 and 3.5 / 6.7 deg). Now
// the 1 s rate about the vertical, with the roll-rate and turn-change weights: the AHRS
// targets hold (bank within 1 deg, heading within 2 deg).
TEST(AhrsFlight, AKnownAirspeedDoesNotTakeTurbulenceForATurn) {
  struct Case {
    double turn_dps;
    const char* what;
  };
  for (const Case& c : {Case{0.0, "straight"}, Case{0.5, "0.5 deg/s turn"}}) {
    NodeConfig config = gyro_flight_config(100.0, 60.0, false);
    config.sim.vibration_g = 0.3;
    sim::ProfileOptions p;
    p.speed_kt = 100.0;
    p.turbulence = sim::Turbulence::kLight;
    if (c.turn_dps == 0.0) {
      p.kind = sim::ProfileKind::kCruise;
      p.gust_g = 0.0;
      p.speed_change_kt = 0.0;
    } else {
      p.kind = sim::ProfileKind::kTurn;
      p.turn_rate_deg_s = c.turn_dps;
      p.straight_s = 40.0;
      p.turn_s = 120.0;
      p.roll_rate_deg_s = 5.0;
    }
    config.ahrs.airspeed_kt = 100.0;
    const CruiseAudit with = audit_calibrated(config, p, 20.0, 200.0, nullptr);
    std::printf("light turbulence + 0.3 g vibration, %s, 100 kt known: attitude %.2f deg, heading %.2f deg, valid "
                "%ld / %ld of %ld\n",
                c.what, with.worst_attitude_deg, with.worst_heading_deg, with.attitude_valid, with.heading_valid,
                with.samples);
    EXPECT_GT(with.attitude_valid, with.samples * 9 / 10) << c.what;
    EXPECT_LE(with.worst_attitude_deg, 1.0) << c.what;
    EXPECT_LE(with.worst_heading_deg, 2.0) << c.what;
  }
}
