#include "components/attitude_heading/attitude_heading.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>

#include "interfaces/frames.hpp"
#include "libraries/heading_math/heading_math.hpp"

using namespace strapdown;
namespace hm = strapdown::heading_math;

namespace {

// The geometry tests feed unrelated attitudes one after another: per sample, no filtering.
NodeConfig per_sample() {
  NodeConfig c;
  c.attitude.filter_tau_s = 0.0;
  return c;
}

struct Rig {
  NodeConfig config = per_sample();
  IdentityCalibration identity;
  SampleQueue in;
  SolutionQueue out;
  AttitudeHeading attitude{config.attitude, identity, in, out};
};

SensorSample sample_at(double heading_deg, double pitch_deg, double roll_deg, const Eigen::Vector3d& field_ned_G,
                       TimeNs t_ns = 0) {
  const Eigen::Matrix3d c_bn = body_from_ned(deg_to_rad(heading_deg), deg_to_rad(pitch_deg), deg_to_rad(roll_deg));
  SensorSample s;
  s.time_ns = t_ns;
  s.mag_G = c_bn * field_ned_G;
  s.acc_g = c_bn * Eigen::Vector3d(0, 0, -1);
  return s;
}

}  // namespace

TEST(AttitudeHeading, SpecificForceConventionsMatchTheDesign) {
  // level at rest (0,0,-1); nose up 30 deg (+0.5, 0, -0.866); right wing down 30 deg (0, -0.5, -0.866)
  auto t = hm::tilt_from_specific_force({0, 0, -1});
  EXPECT_NEAR(rad_to_deg(t.pitch_rad), 0.0, 1e-12);
  EXPECT_NEAR(rad_to_deg(t.roll_rad), 0.0, 1e-12);
  t = hm::tilt_from_specific_force({0.5, 0, -std::sqrt(3.0) / 2});
  EXPECT_NEAR(rad_to_deg(t.pitch_rad), 30.0, 1e-12);
  t = hm::tilt_from_specific_force({0, -0.5, -std::sqrt(3.0) / 2});
  EXPECT_NEAR(rad_to_deg(t.roll_rad), 30.0, 1e-12);
  EXPECT_TRUE((body_from_ned(0, deg_to_rad(30), 0) * Eigen::Vector3d(0, 0, -1)).isApprox(Eigen::Vector3d(0.5, 0, -std::sqrt(3.0) / 2)));
}

TEST(AttitudeHeading, RecoversThousandsOfRandomAttitudesTo1e9Degrees) {
  Rig rig;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> heading(0.0, 360.0), pitch(-85.0, 85.0), roll(-180.0, 180.0),
      dip(-80.0, 80.0);
  double worst_heading = 0, worst_pitch = 0, worst_roll = 0;
  for (int i = 0; i < 5000; ++i) {
    const double h = heading(rng), p = pitch(rng), r = roll(rng);
    const Eigen::Vector3d field = field_ned(0.5, dip(rng), 0.0);
    const AttitudeSolution s = rig.attitude.solve(sample_at(h, p, r, field, i * 10 * kNsPerMs));
    worst_heading = std::max(worst_heading, std::abs(wrap_180(s.heading_mag_deg - h)));
    worst_pitch = std::max(worst_pitch, std::abs(s.pitch_deg - p));
    worst_roll = std::max(worst_roll, std::abs(wrap_180(s.roll_deg - r)));
  }
  EXPECT_LT(worst_heading, 1e-9);
  EXPECT_LT(worst_pitch, 1e-9);
  EXPECT_LT(worst_roll, 1e-9);
}

// The node's solve takes eq. 2's sines and cosines from the specific force's ratios instead of the
// sincos of the angles atan2 made (heading_math::tilt_and_trig_from_specific_force): the angles are
// the same bits, the sines and cosines within a few ulp, and the heading is as accurate against the
// true attitude as the sincos of the angles made it.
TEST(AttitudeHeading, TiltRatiosAreTheAnglesSinesAndCosinesToAFewUlp) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), log_g(-3.0, 3.0);
  double worst_trig = 0;
  int compared = 0;
  for (int i = 0; i < 200000; ++i) {
    Eigen::Vector3d f(unit(rng), unit(rng), unit(rng));
    if (f.norm() < 1e-3) continue;
    f *= std::pow(10.0, log_g(rng)) / f.norm();
    const hm::ForceTilt t = hm::tilt_and_trig_from_specific_force(f);
    const hm::Tilt angles = hm::tilt_from_specific_force(f);
    ASSERT_EQ(t.angles.pitch_rad, angles.pitch_rad);
    ASSERT_EQ(t.angles.roll_rad, angles.roll_rad);
    const hm::TiltTrig by_angle = hm::trig_of(angles);
    for (const auto& [ratio, sincos] : {std::pair{t.trig.sin_pitch, by_angle.sin_pitch}, {t.trig.cos_pitch, by_angle.cos_pitch},
                                        {t.trig.sin_roll, by_angle.sin_roll}, {t.trig.cos_roll, by_angle.cos_roll}}) {
      worst_trig = std::max(worst_trig, std::abs(ratio - sincos));
    }
    ++compared;
  }
  std::printf("tilt ratios against sincos of the angles, %d vectors: worst %.3g (1 ulp of 1: %.3g)\n", compared, worst_trig,
              std::numeric_limits<double>::epsilon());
  EXPECT_GT(compared, 190000);
  EXPECT_LE(worst_trig, 4 * std::numeric_limits<double>::epsilon());
}

TEST(AttitudeHeading, HeadingFromTheTiltRatiosIsAsAccurateAsFromTheAnglesSincos) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> heading(0.0, 360.0), pitch(-85.0, 85.0), roll(-180.0, 180.0), dip(-80.0, 80.0);
  double worst_ratio = 0, worst_sincos = 0, sum_sq_ratio = 0, sum_sq_sincos = 0;
  constexpr int kAttitudes = 100000;
  for (int i = 0; i < kAttitudes; ++i) {
    const double h = heading(rng);
    const SensorSample s = sample_at(h, pitch(rng), roll(rng), field_ned(0.5, dip(rng), 0.0));
    const hm::ForceTilt t = hm::tilt_and_trig_from_specific_force(s.acc_g);
    const double e_ratio = std::abs(wrap_180(hm::heading_deg(hm::horizontal_field(s.mag_G, t.trig)) - h));
    const double e_sincos = std::abs(wrap_180(hm::heading_deg(hm::horizontal_field(s.mag_G, t.angles)) - h));
    worst_ratio = std::max(worst_ratio, e_ratio);
    worst_sincos = std::max(worst_sincos, e_sincos);
    sum_sq_ratio += e_ratio * e_ratio;
    sum_sq_sincos += e_sincos * e_sincos;
  }
  const double rms_ratio = std::sqrt(sum_sq_ratio / kAttitudes), rms_sincos = std::sqrt(sum_sq_sincos / kAttitudes);
  std::printf("heading error against the true attitude, %d attitudes: ratios worst %.3g rms %.3g deg, sincos of the "
              "angles worst %.3g rms %.3g deg\n",
              kAttitudes, worst_ratio, rms_ratio, worst_sincos, rms_sincos);
  // Both are rounding noise of the output (the attitude itself is built in doubles): measured, the
  // ratios' worst is 1.5 ulp of a heading above 256 deg where the sincos path's is 1 ulp, and the rms
  // differ by 0.5 %. Held to 2 ulp of 360 deg and the rms within 2 % of each other.
  const double ulp_360 = std::nextafter(360.0, 0.0) - std::nextafter(std::nextafter(360.0, 0.0), 0.0);
  EXPECT_LE(worst_ratio, 2 * ulp_360);
  EXPECT_LE(worst_sincos, 2 * ulp_360);
  EXPECT_LT(std::abs(rms_ratio - rms_sincos), 0.02 * rms_sincos);
}

// sqrt(f_y^2 + f_z^2) instead of hypot where the squares can neither underflow nor overflow: the
// pitch within 2 ulp of hypot's; outside that range (and for NaN or infinity) hypot's, bit for bit.
TEST(AttitudeHeading, PitchFromTheSquareRootIsHypotsToTwoUlpAndHypotsOutsideItsRange) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), log_g(-3.0, 3.0);
  double worst_ulp = 0;
  for (int i = 0; i < 200000; ++i) {
    Eigen::Vector3d f(unit(rng), unit(rng), unit(rng));
    f *= std::pow(10.0, log_g(rng));
    const double by_hypot = std::atan2(f.x(), std::hypot(f.y(), f.z()));
    const double pitch = hm::tilt_from_specific_force(f).pitch_rad;
    const double ulp = std::abs(std::nextafter(by_hypot, 10.0) - by_hypot);
    worst_ulp = std::max(worst_ulp, std::abs(pitch - by_hypot) / ulp);
  }
  std::printf("pitch through sqrt against hypot, 200000 vectors: worst %.2f ulp\n", worst_ulp);
  EXPECT_LE(worst_ulp, 2.0);
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  for (const Eigen::Vector3d& f : {Eigen::Vector3d(1, 1e-120, -1e-120), Eigen::Vector3d(1e300, 1e160, 1e160),
                                   Eigen::Vector3d(0.5, nan, inf), Eigen::Vector3d(0.5, inf, -1), Eigen::Vector3d(0.5, 0, 0)}) {
    EXPECT_EQ(bits(hm::tilt_from_specific_force(f).pitch_rad), bits(std::atan2(f.x(), std::hypot(f.y(), f.z()))))
        << f.transpose();
  }
}

// Where the ratios are not defined (on the vertical the roll is arbitrary; zero, NaN, infinite) or
// would lose precision (squares that underflow or overflow), the sines and cosines are the angles'
// own, bit for bit, as before the ratios.
TEST(AttitudeHeading, TiltOnTheVerticalOrOutOfRangeUsesTheAnglesOwnSinesAndCosines) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  for (const Eigen::Vector3d& f : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-2, 0, 0), Eigen::Vector3d(0, 0, 0),
                                  Eigen::Vector3d(0.5, -0.0, 0.0), Eigen::Vector3d(nan, 0, -1), Eigen::Vector3d(0, nan, -1),
                                  Eigen::Vector3d(inf, 0, -1), Eigen::Vector3d(0, -inf, -1), Eigen::Vector3d(0, 0, -inf),
                                  Eigen::Vector3d(1e-120, 1e-120, -1e-120), Eigen::Vector3d(1e120, 1e120, -1e120),
                                  Eigen::Vector3d(1e101, 0, -1)}) {
    const hm::ForceTilt t = hm::tilt_and_trig_from_specific_force(f);
    const hm::TiltTrig by_angle = hm::trig_of(hm::tilt_from_specific_force(f));
    EXPECT_EQ(bits(t.trig.sin_pitch), bits(by_angle.sin_pitch)) << f.transpose();
    EXPECT_EQ(bits(t.trig.cos_pitch), bits(by_angle.cos_pitch)) << f.transpose();
    EXPECT_EQ(bits(t.trig.sin_roll), bits(by_angle.sin_roll)) << f.transpose();
    EXPECT_EQ(bits(t.trig.cos_roll), bits(by_angle.cos_roll)) << f.transpose();
  }
  // Just inside the range the ratios are used, and are right.
  const hm::ForceTilt t = hm::tilt_and_trig_from_specific_force({0, -1e-99, -1e-99});
  EXPECT_NEAR(t.trig.sin_roll, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(t.trig.cos_pitch, 1.0, 1e-15);
}

TEST(AttitudeHeading, HeadingIsAlwaysInZeroTo360) {
  for (double h : {0.0, 1e-13, 90.0, 180.0, 270.0, 359.9999999999, -1e-13}) {
    const double out = hm::heading_deg({std::cos(deg_to_rad(h)), -std::sin(deg_to_rad(h))});
    EXPECT_GE(out, 0.0);
    EXPECT_LT(out, 360.0);
  }
}

// The note's eq. 3, case by case (its Yh has the opposite sign to our FRD Yh: heading = atan2(-Yh, Xh)).
TEST(AttitudeHeading, QuadrantCasesOfEquation3) {
  EXPECT_DOUBLE_EQ(hm::heading_deg({1, 0}), 0.0);     // Yh = 0, Xh > 0: north
  EXPECT_DOUBLE_EQ(hm::heading_deg({-1, 0}), 180.0);  // Yh = 0, Xh < 0: south
  EXPECT_DOUBLE_EQ(hm::heading_deg({0, -1}), 90.0);   // Xh = 0, field to the left: east
  EXPECT_DOUBLE_EQ(hm::heading_deg({0, 1}), 270.0);   // Xh = 0, field to the right: west
  EXPECT_NEAR(hm::heading_deg({1, -1}), 45.0, 1e-12);
  EXPECT_NEAR(hm::heading_deg({-1, -1}), 135.0, 1e-12);
  EXPECT_NEAR(hm::heading_deg({-1, 1}), 225.0, 1e-12);
  EXPECT_NEAR(hm::heading_deg({1, 1}), 315.0, 1e-12);
}

// Figure 4: heading error from pitch without tilt compensation at dip 40 deg. Closed form: a body
// pitched by theta sees Xb = H cos(psi) cos(theta) - Z sin(theta), Yb = -H sin(psi), so the
// uncompensated heading is atan2(H sin(psi), H cos(psi) cos(theta) - Z sin(theta)).
TEST(AttitudeHeading, Figure4UncompensatedPitchErrorMatchesTheClosedFormAndCompensationRemovesIt) {
  Rig rig;
  const double dip = 40.0;
  const Eigen::Vector3d field = field_ned(0.5, dip, 0.0);
  const double h = field.x(), z = field.z();
  double largest_uncompensated = 0.0;
  for (double pitch : {-30.0, -10.0, 5.0, 10.0, 20.0, 30.0}) {
    for (double heading = 0.0; heading < 360.0; heading += 7.5) {
      const SensorSample s = sample_at(heading, pitch, 0.0, field);
      const double th = deg_to_rad(pitch), ps = deg_to_rad(heading);
      const double closed = rad_to_deg(std::atan2(h * std::sin(ps), h * std::cos(ps) * std::cos(th) - z * std::sin(th)));
      const double uncompensated = hm::uncompensated_heading_deg(s.mag_G);
      EXPECT_NEAR(wrap_180(uncompensated - closed), 0.0, 1e-9) << pitch << " " << heading;
      largest_uncompensated = std::max(largest_uncompensated, std::abs(wrap_180(uncompensated - heading)));
      EXPECT_NEAR(wrap_180(rig.attitude.solve(s).heading_mag_deg - heading), 0.0, 1e-9);
    }
  }
  // The figure's point: tens of degrees at 30 deg pitch without compensation.
  EXPECT_GT(largest_uncompensated, 20.0);
}

TEST(AttitudeHeading, NearVerticalPitchFlagsTheHeadingRatherThanMakingItUp) {
  Rig rig;
  const AttitudeSolution s = rig.attitude.solve(sample_at(10.0, 85.0, 0.0, field_ned(0.5, 60, 0)));
  EXPECT_TRUE(s.flags & flag::kPitchLimit);
  EXPECT_TRUE(s.attitude_valid);  // pitch itself is still good
  const AttitudeSolution ok = rig.attitude.solve(sample_at(10.0, 79.0, 0.0, field_ned(0.5, 60, 0), kNsPerMs));
  EXPECT_FALSE(ok.flags & flag::kPitchLimit);
}

TEST(AttitudeHeading, MeasuresFieldStrengthAndDip) {
  Rig rig;
  const AttitudeSolution s = rig.attitude.solve(sample_at(123.0, 20.0, -35.0, field_ned(0.47, 63.0, 0)));
  EXPECT_NEAR(s.field_strength_G, 0.47, 1e-12);
  EXPECT_NEAR(s.dip_deg, 63.0, 1e-9);
}

TEST(AttitudeHeading, HeadingRateFollowsATurnThroughNorth) {
  HeadingRateEstimator rate(1.0, 0.5);
  double last = 0.0;
  for (int i = 0; i <= 300; ++i) {
    const double t = i * 0.01;
    last = rate.update(from_seconds(t), wrap_360(355.0 + 3.0 * t));  // crosses 360 -> 0
  }
  EXPECT_NEAR(last, 3.0, 1e-9);
  EXPECT_TRUE(rate.ready());
}

TEST(AttitudeHeading, HeadingRateIsNotKnownUntilAFullWindowHasComeIn) {
  HeadingRateEstimator rate(1.0, 0.5);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(rate.update(from_seconds(i * 0.01), 10.0 + 2.0 * i * 0.01), 0.0) << i;
    EXPECT_FALSE(rate.ready()) << i;
  }
  EXPECT_NEAR(rate.update(from_seconds(1.0), 12.0), 2.0, 1e-9);
  EXPECT_TRUE(rate.ready());
}

TEST(AttitudeHeading, HeadingRateHistoryRestartsWhenTimeGoesBackward) {
  HeadingRateEstimator rate(1.0, 0.5);
  for (int i = 0; i <= 150; ++i) rate.update(from_seconds(10.0 + i * 0.01), 3.0 * i * 0.01);
  EXPECT_TRUE(rate.ready());
  EXPECT_EQ(rate.update(from_seconds(5.0), 200.0), 0.0);  // no 'rate' across a backward jump
  EXPECT_FALSE(rate.ready());
  for (int i = 1; i <= 110; ++i) rate.update(from_seconds(5.0 + i * 0.01), 200.0 + 1.0 * i * 0.01);
  EXPECT_NEAR(rate.update(from_seconds(6.11), 201.11), 1.0, 1e-6);
}

TEST(AttitudeHeading, HeadingRateAfterAGapIsNotKnownUntilAFullWindowAgain) {
  HeadingRateEstimator rate(1.0, 0.5);
  for (int i = 0; i <= 200; ++i) rate.update(from_seconds(i * 0.01), 0.0);
  ASSERT_TRUE(rate.ready());
  // A 1e6 s hole in the input: what was quiet before says nothing about after.
  rate.update(from_seconds(1e6), 90.0);
  EXPECT_FALSE(rate.ready());
  for (int i = 1; i < 100; ++i) {
    rate.update(from_seconds(1e6 + i * 0.01), 90.0 + 2.0 * i * 0.01);
    EXPECT_FALSE(rate.ready()) << i;
  }
  EXPECT_NEAR(rate.update(from_seconds(1e6 + 1.0), 92.0), 2.0, 1e-6);
}

TEST(AttitudeHeading, HeadingRateAtTenKilohertzReadsATwoDegreePerSecondTurn) {
  // The old 1024-entry history covered 0.1 s at 10 kHz and read 0 deg/s here.
  HeadingRateEstimator rate(1.0, 0.5);
  double last = 0.0;
  for (int i = 0; i <= 30000; ++i) last = rate.update(i * 100'000LL, wrap_360(359.0 + 2.0 * i * 1e-4));
  EXPECT_TRUE(rate.ready());
  EXPECT_NEAR(last, 2.0, 1e-6);
}

TEST(AttitudeHeading, HeadingRateStaysExactOverHoursOfTurningAtOneKilohertz) {
  // The sums live in coordinates centred on the newest sample: nothing grows with time or
  // with the number of turns, so there is no cancellation to lose digits to.
  HeadingRateEstimator rate(1.0, 0.5);
  double last = 0.0;
  const TimeNs start = from_seconds(86400.0 * 365);  // a year of uptime on the clock
  for (long i = 0; i <= 4'000'000; ++i) {
    last = rate.update(start + i * 1'000'000LL, wrap_360(7.0 * static_cast<double>(i) * 1e-3));  // 7 deg/s, 77 turns
  }
  EXPECT_NEAR(last, 7.0, 1e-7);
}

TEST(AttitudeHeading, HeadingRateNoiseIsTheWeightedLeastSquaresPrediction) {
  // White heading noise sigma at rate fs, exponential weights of time constant T = window / 2:
  // var(slope) = sigma^2 / (4 fs T^3). MEMS-grade: 2 deg per sample at 100 Hz, 1 s window ->
  // 0.28 deg/s, a fifth of the 1.5 deg/s gate (a two-point difference 0.5 s apart: 5.7 deg/s).
  HeadingRateEstimator rate(1.0, 0.5);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 2.0);
  double sum = 0, sum_sq = 0;
  int n = 0;
  for (int i = 0; i < 200000; ++i) {
    const double r = rate.update(from_seconds(i * 0.01), wrap_360(100.0 + noise(rng)));
    if (i > 500) {
      sum += r;
      sum_sq += r * r;
      ++n;
    }
  }
  const double mean = sum / n, sd = std::sqrt(sum_sq / n - mean * mean);
  const double predicted = std::sqrt(4.0 / (4.0 * 100.0 * std::pow(0.5, 3)));
  std::printf("rate noise %.3f deg/s rms, predicted %.3f\n", sd, predicted);
  EXPECT_NEAR(sd, predicted, 0.1 * predicted);
  EXPECT_NEAR(mean, 0.0, 0.01);
}

TEST(AttitudeHeading, LowPassCornerIsInSecondsAtAnyRateAndNeverBlendsAcrossAGap) {
  // A unit step through two stages of tau = 0.1 s: 1 - (1 + t/tau) e^(-t/tau) at t, whatever the rate.
  for (double rate_Hz : {10.0, 100.0, 1000.0, 10000.0}) {
    VectorLowPass lp(0.1, 0.5);
    lp.update(0, Eigen::Vector3d::Zero());
    const auto steps = static_cast<long>(std::llround(0.2 * rate_Hz));
    Eigen::Vector3d y;
    for (long i = 1; i <= steps; ++i) y = lp.update(from_seconds(static_cast<double>(i) / rate_Hz), Eigen::Vector3d(1, 2, 3));
    const double expected = 1.0 - 3.0 * std::exp(-2.0);
    // the discrete stages lead by about half a sample: 0.1 at 10 Hz, 0.013 at 100 Hz
    EXPECT_NEAR(y.x(), expected, 0.15 * 10.0 / rate_Hz + 1e-3) << rate_Hz;
    EXPECT_NEAR(y.z(), 3.0 * y.x(), 1e-12);
  }
  VectorLowPass lp(0.1, 0.5);
  lp.update(0, Eigen::Vector3d::Zero());
  EXPECT_EQ(lp.update(from_seconds(10.0), Eigen::Vector3d(1, 1, 1)), Eigen::Vector3d(1, 1, 1));  // restarted
}

TEST(AttitudeHeading, MissingSampleIsPublishedFlaggedNotStale) {
  Rig rig;
  rig.in.push(sample_at(10, 0, 0, field_ned(0.5, 60, 0)));
  rig.attitude.run({0, 0, 0.01});
  AttitudeSolution s;
  ASSERT_TRUE(rig.out.pop(s));
  EXPECT_TRUE(s.attitude_valid);
  rig.attitude.run({1, 10 * kNsPerMs, 0.01});  // nothing queued
  ASSERT_TRUE(rig.out.pop(s));
  EXPECT_TRUE(s.flags & flag::kNoSample);
  EXPECT_FALSE(s.attitude_valid);
}

TEST(AttitudeHeading, AppliesTheActiveCalibration) {
  class Fixed final : public CalibrationSource {
   public:
    Calibration c;
    const Calibration& active() const override { return c; }
  } cal;
  cal.c.hard_iron_G = {0.1, -0.05, 0.02};
  cal.c.calibrated = true;
  NodeConfig config;
  SampleQueue in;
  SolutionQueue out;
  AttitudeHeading attitude(config.attitude, cal, in, out);
  SensorSample s = sample_at(200.0, 0, 0, field_ned(0.5, 60, 0));
  s.mag_G += cal.c.hard_iron_G;
  const AttitudeSolution sol = attitude.solve(s);
  EXPECT_NEAR(sol.heading_mag_deg, 200.0, 1e-9);
  EXPECT_FALSE(sol.flags & flag::kUncalibrated);
}

TEST(AttitudeHeading, IdentityCalibrationIsReportedUncalibrated) {
  Rig rig;
  EXPECT_TRUE(rig.attitude.solve(sample_at(0, 0, 0, field_ned(0.5, 60, 0))).flags & flag::kUncalibrated);
}

TEST(AttitudeHeading, TwoAxisTiltSensorGivesTheAnglesDirectly) {
  NodeConfig config;
  config.attitude.tilt_sensor = TiltSensorKind::kTwoAxis;
  IdentityCalibration identity;
  SampleQueue in;
  SolutionQueue out;
  AttitudeHeading attitude(config.attitude, identity, in, out);
  SensorSample s = sample_at(77.0, 12.0, -8.0, field_ned(0.5, 60, 0));
  s.acc_g = {0, 0, 0};  // unused
  s.tilt_pitch_deg = 12.0;
  s.tilt_roll_deg = -8.0;
  const AttitudeSolution sol = attitude.solve(s);
  EXPECT_NEAR(sol.heading_mag_deg, 77.0, 1e-9);
  EXPECT_NEAR(sol.pitch_deg, 12.0, 1e-12);
  EXPECT_NEAR(sol.dip_deg, 60.0, 1e-9);
}


namespace {
class TableSource final : public CalibrationSource {
 public:
  const Calibration& active() const override { return table; }
  Calibration table{};
};

// The heading the node published before the compass swing existed: the geometry alone.
double heading_without_swing(const SensorSample& s) {
  const hm::ForceTilt tilt = hm::tilt_and_trig_from_specific_force(s.acc_g);
  return hm::heading_deg(hm::horizontal_field(s.mag_G, tilt.trig));
}
}  // namespace

TEST(AttitudeHeading, ZeroDeviationCoefficientsLeaveTheHeadingBitIdentical) {
  NodeConfig config = per_sample();
  TableSource calibrated;
  calibrated.table.calibrated = true;  // a stored calibration whose swing is all zero
  SampleQueue in;
  SolutionQueue out;
  AttitudeHeading attitude(config.attitude, calibrated, in, out);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> heading(0.0, 360.0), pitch(-70.0, 70.0), roll(-90.0, 90.0);
  long differing = 0;
  for (int i = 0; i < 20000; ++i) {
    const SensorSample s = sample_at(heading(rng), pitch(rng), roll(rng), {0.2, 0.0, 0.4}, i * kNsPerMs);
    const AttitudeSolution sol = attitude.solve(s);
    // Bit for bit, not "near": without a swing nothing may change.
    if (sol.heading_mag_deg != heading_without_swing(s)) ++differing;
  }
  EXPECT_EQ(differing, 0);
}

TEST(AttitudeHeading, DeviationCoefficientsSubtractDeltaOfTheIndicatedHeading) {
  NodeConfig config = per_sample();
  TableSource swung;
  swung.table.calibrated = true;
  swung.table.deviation = {1.5, -2.0, 0.75, 0.5, -0.25};
  SampleQueue in;
  SolutionQueue out;
  AttitudeHeading attitude(config.attitude, swung, in, out);
  double worst = 0, largest_shift = 0;
  for (int h = 0; h < 360; h += 5) {
    const SensorSample s = sample_at(h, 3.0, -2.0, {0.2, 0.0, 0.4}, h * kNsPerMs);
    const double indicated = heading_without_swing(s);
    const double psi = deg_to_rad(indicated);
    const double delta = 1.5 - 2.0 * std::sin(psi) + 0.75 * std::cos(psi) + 0.5 * std::sin(2 * psi) - 0.25 * std::cos(2 * psi);
    const double published = attitude.solve(s).heading_mag_deg;
    worst = std::max(worst, std::abs(wrap_180(published - (indicated - delta))));
    largest_shift = std::max(largest_shift, std::abs(wrap_180(published - indicated)));
    EXPECT_GE(published, 0.0);
    EXPECT_LT(published, 360.0);
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(largest_shift, 3.0);  // the correction is really applied (|delta| reaches 1.5 + 2.2 + ...)
}

// The compass swing over CAN measures the compass, not the corrected heading: the tap carries the
// heading before the deviation, every frame, and says when none could be computed.
TEST(AttitudeHeading, TheHeadingTapCarriesTheHeadingBeforeTheSwingDeviationEveryFrame) {
  NodeConfig config = per_sample();
  TableSource swung;
  swung.table.calibrated = true;
  swung.table.deviation = {1.5, -2.0, 0.75, 0.5, -0.25};
  SampleQueue in;
  SolutionQueue out;
  CompassHeadingTapQueue tap;
  AttitudeHeading attitude(config.attitude, swung, in, out, &tap);
  for (int h = 0; h < 360; h += 15) {
    const SensorSample s = sample_at(h, 3.0, -2.0, {0.2, 0.0, 0.4}, (h + 1) * kNsPerMs);
    in.push(s);
    attitude.run(FrameContext{});
    AttitudeSolution published;
    ASSERT_TRUE(out.pop_latest(published));
    CompassHeading tapped;
    ASSERT_TRUE(tap.pop_latest(tapped));
    EXPECT_EQ(tapped.time_ns, s.time_ns);
    EXPECT_TRUE(tapped.computable);
    EXPECT_EQ(tapped.heading_deg, heading_without_swing(s)) << "bit for bit the uncorrected heading at " << h;
    EXPECT_NEAR(published.heading_mag_deg, swung.table.deviation.corrected_deg(tapped.heading_deg), 1e-9);
  }
  attitude.run(FrameContext{0, 400 * kNsPerMs, 0.01});  // a frame without a sample
  CompassHeading missing;
  ASSERT_TRUE(tap.pop_latest(missing));
  EXPECT_FALSE(missing.computable);
  EXPECT_EQ(missing.time_ns, 400 * kNsPerMs);
}

// Issue 9 item 5: one counter shape for every component.
TEST(AttitudeHeading, CountsItsSolutionsTheFramesWithoutASampleAndTheUnusableTiltSamples) {
  Rig r;
  const Eigen::Vector3d field(0.2, 0.0, 0.4);
  r.in.push(sample_at(10, 0, 0, field, 0));
  r.attitude.run(FrameContext{0, 0, 0.01});
  r.attitude.run(FrameContext{1, 10'000'000, 0.01});  // nothing new in the queue
  SensorSample faulty = sample_at(10, 0, 0, field, 20'000'000);
  faulty.flags = flag::kAccNotFinite;
  r.in.push(faulty);
  r.attitude.run(FrameContext{2, 20'000'000, 0.01});
  const AttitudeHeading::Counters& c = r.attitude.counters();
  EXPECT_EQ(c.solved, 3u);
  EXPECT_EQ(c.no_sample, 1u);
  EXPECT_EQ(c.tilt_unusable, 2u) << "the frame without a sample and the faulty one";
}
