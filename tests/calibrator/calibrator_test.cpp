// calibrator: sample selection, the planar (note) and ellipsoid fits, leveling, and the
// rejections a user can act on. Data come from the full simulated chain (sensor head with the
// note's Table 1 errors, set/reset, acquisition), as the node would see them.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdio>

#include "components/attitude_heading/attitude_heading.hpp"
#include "libraries/calibrator/calibrator.hpp"
#include "components/sensor_acquisition/sensor_acquisition.hpp"
#include "components/set_reset_sequencer/set_reset_sequencer.hpp"
#include "interfaces/frames.hpp"
#include "libraries/heading_math/heading_math.hpp"
#include "platform/sim/sim_clock.hpp"
#include "platform/sim/sim_sensor_port.hpp"

using namespace strapdown;
using ::testing::HasSubstr;

namespace {

// Hard iron up to 400 mG and soft iron of +/-10 % scale, +/-5 % cross-coupling (symmetric: the
// antisymmetric part is a rotation no magnetometer-only fit can see). The 12-bit +/-800 mG ADC
// would saturate with 400 mG of hard iron on a 500 mG field, so these runs use a 13-bit +/-1.6 G
// ADC: the same 0.39 mG per count.
const Eigen::Vector3d kHardIron_G(0.40, -0.35, 0.25);
Eigen::Matrix3d soft_iron() {
  Eigen::Matrix3d s;
  s << 1.10, 0.05, -0.03, 0.05, 0.92, 0.04, -0.03, 0.04, 1.05;
  return s;
}

NodeConfig installed_config(double dip_deg, double field_G = 0.5) {
  NodeConfig c;
  c.mag.adc_bits = 13;
  c.mag.adc_ref_V = 1.024;
  c.mag.max_field_G = 2.0;
  c.sim.dip_deg = dip_deg;
  c.sim.field_total_G = field_G;
  c.sim.hard_iron_G = {kHardIron_G.x(), kHardIron_G.y(), kHardIron_G.z()};
  const Eigen::Matrix3d s = soft_iron();
  c.sim.soft_iron = {s(0, 0), s(0, 1), s(0, 2), s(1, 0), s(1, 1), s(1, 2), s(2, 0), s(2, 1), s(2, 2)};
  return c;
}

struct Flight {
  std::vector<SensorSample> samples;
  std::vector<double> heading_mag_deg;  // truth
};

Flight fly(const NodeConfig& config, sim::ProfileOptions p, double duration_s) {
  p.seed = config.sim.seed;
  const sim::Trajectory trajectory(p);
  SimClock clock;
  sim::SimSensorPort sensor(config, trajectory, clock);
  MeasurementQueue measurements;
  SampleQueue queue;
  SetResetSequencer sequencer(config.set_reset, config.mag, sensor, clock, measurements);
  SensorAcquisition acquisition(config.mag, config.acc, config.temp, config.attitude, &measurements, nullptr, queue);
  Flight f;
  const auto frames = static_cast<std::uint64_t>(duration_s * config.frame.rate_Hz);
  for (std::uint64_t i = 0; i < frames; ++i) {
    const TimeNs t = static_cast<TimeNs>(std::llround(static_cast<double>(i) * 1e9 / config.frame.rate_Hz));
    clock.set_ns(t);
    const FrameContext frame{i, t, 1.0 / config.frame.rate_Hz};
    run_through_wake_ups(sequencer, frame, clock);
    acquisition.run(frame);
    SensorSample s;
    if (!queue.pop(s)) continue;
    f.samples.push_back(s);
    f.heading_mag_deg.push_back(wrap_360(trajectory.at(to_seconds(s.time_ns)).heading_deg - config.sim.declination_deg));
  }
  return f;
}

sim::ProfileOptions profile(sim::ProfileKind kind) {
  sim::ProfileOptions p;
  p.kind = kind;
  return p;
}
sim::ProfileOptions tilt_sweep(double limit_deg) {
  sim::ProfileOptions p = profile(sim::ProfileKind::kTiltSweep);
  p.tilt_limit_deg = limit_deg;
  return p;
}

FitResult calibrate(const Flight& f, CalibrationMethod method, double expected_field_G) {
  CalibratorOptions o;
  o.method = method;
  o.expected_field_G = expected_field_G;
  auto c = std::make_unique<Calibrator>(o);
  for (const SensorSample& s : f.samples) {
    if (c->add(s) != CollectionState::kCollecting) break;
  }
  return c->fit(CalibrationRecord{});
}

// Heading through the pipeline's own geometry with a calibration applied.
double heading_rms_deg(const Flight& f, const Calibration& cal) {
  double sum = 0;
  for (std::size_t i = 0; i < f.samples.size(); ++i) {
    const SensorSample& s = f.samples[i];
    const auto tilt = heading_math::tilt_from_specific_force(cal.apply_acc(s.acc_g));
    const double h = heading_math::heading_deg(heading_math::horizontal_field(cal.apply_mag(s.mag_G), tilt));
    sum += std::pow(wrap_180(h - f.heading_mag_deg[i]), 2);
  }
  return std::sqrt(sum / static_cast<double>(f.samples.size()));
}

SensorSample synthetic(double t_s, const Eigen::Vector3d& mag_G, const Eigen::Vector3d& acc_g = {0, 0, -1}) {
  SensorSample s;
  s.time_ns = from_seconds(t_s);
  s.mag_G = mag_G;
  s.acc_g = acc_g;
  return s;
}

}  // namespace

TEST(Calibrator, EllipsoidFitRecoversHardIronWithinOneMilligaussAndSoftIronWithinHalfAPercent) {
  const NodeConfig config = installed_config(60.0);
  const FitResult r = calibrate(fly(config, profile(sim::ProfileKind::kTumble), 120.0), CalibrationMethod::kEllipsoid, 0.5);
  ASSERT_TRUE(r.accepted) << r.reason;
  const Eigen::Vector3d hard_error_mG = 1000.0 * (r.record.table.hard_iron_G - kHardIron_G);
  const Eigen::Matrix3d truth = soft_iron().inverse();
  const double diagonal = truth.diagonal().mean();
  const double soft_error_pct = 100.0 * (r.record.table.soft_iron - truth).cwiseAbs().maxCoeff() / diagonal;
  std::printf("ellipsoid recovery: %zu samples, hard-iron error %.3f %.3f %.3f mG, soft-iron max element error %.3f %%, "
              "rms %.2f mG, coverage %.0f %%\n", r.quality.sample_count, hard_error_mG.x(), hard_error_mG.y(),
              hard_error_mG.z(), soft_error_pct, r.quality.rms_residual_mG, r.quality.coverage_pct);
  EXPECT_LT(hard_error_mG.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT(soft_error_pct, 0.5);
  EXPECT_GE(r.quality.sample_count, 300u);
}

TEST(Calibrator, TheNotesTwentyFourOrientationsAreEnoughForTheEllipsoidFit) {
  const NodeConfig config = installed_config(60.0);
  const FitResult r = calibrate(fly(config, profile(sim::ProfileKind::kOrientations24), 120.0), CalibrationMethod::kEllipsoid, 0.5);
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_LT((1000.0 * (r.record.table.hard_iron_G - kHardIron_G)).cwiseAbs().maxCoeff(), 1.0);
}

TEST(Calibrator, EllipsoidHeadingOverATiltSweepToFortyFiveDegreesIsWithinHalfADegreeRms) {
  const NodeConfig config = installed_config(60.0);
  const FitResult r = calibrate(fly(config, profile(sim::ProfileKind::kTumble), 120.0), CalibrationMethod::kEllipsoid, 0.5);
  ASSERT_TRUE(r.accepted) << r.reason;
  const Flight sweep = fly(config, tilt_sweep(45.0), 120.0);
  const double rms = heading_rms_deg(sweep, r.record.table);
  std::printf("tilt sweep +/-45 deg, dip 60: ellipsoid heading rms %.3f deg (uncalibrated %.1f deg)\n", rms,
              heading_rms_deg(sweep, Calibration{}));
  EXPECT_LT(rms, 0.5);
}

TEST(Calibrator, PlanarMethodCorrectsTheLevelHeadingButLeavesTiltErrors) {
  const NodeConfig config = installed_config(60.0);
  const FitResult planar = calibrate(fly(config, profile(sim::ProfileKind::kSwing), 70.0), CalibrationMethod::kPlanar, 0.0);
  ASSERT_TRUE(planar.accepted) << planar.reason;
  // Centre of the (x, y) ellipse: the hard iron plus what the soft iron couples from the constant
  // vertical field into x and y -- a level swing cannot tell them apart; z it cannot see at all.
  const Eigen::Vector3d centre = kHardIron_G + soft_iron() * Eigen::Vector3d(0, 0, 0.5 * std::sin(deg_to_rad(60.0)));
  EXPECT_NEAR(planar.record.table.hard_iron_G.x(), centre.x(), 0.001);
  EXPECT_NEAR(planar.record.table.hard_iron_G.y(), centre.y(), 0.001);
  EXPECT_EQ(planar.record.table.hard_iron_G.z(), 0.0);
  const double level = heading_rms_deg(fly(config, profile(sim::ProfileKind::kSwing), 60.0), planar.record.table);
  const double tilted = heading_rms_deg(fly(config, tilt_sweep(45.0), 120.0), planar.record.table);
  std::printf("planar: level %.2f deg rms, tilted +/-45 %.2f deg rms\n", level, tilted);
  EXPECT_LT(level, 1.0);
  EXPECT_GT(tilted, 5.0 * level);
}

// Prints the comparison table of docs/calibration.md (regenerate with
// build-cal/bin/calibrator_test --gtest_filter='*ComparisonTable*').
TEST(Calibrator, ComparisonTablePlanarAgainstEllipsoidAtTwoDips) {
  std::printf("\n| dip | method (calibrated from) | hard-iron error x/y/z mG | level swing rms deg | tilt sweep +/-45 rms deg |\n");
  std::printf("|---|---|---|---|---|\n");
  for (double dip : {40.0, 70.0}) {
    const NodeConfig config = installed_config(dip);
    const Flight swing = fly(config, profile(sim::ProfileKind::kSwing), 60.0);
    const Flight sweep = fly(config, tilt_sweep(45.0), 120.0);
    struct Row {
      const char* name;
      FitResult fit;
    };
    const Row rows[] = {
        {"uncalibrated", FitResult{true, "", CalibrationRecord{}, {}}},
        {"planar (level swing)", calibrate(fly(config, profile(sim::ProfileKind::kSwing), 70.0), CalibrationMethod::kPlanar, 0.0)},
        {"ellipsoid (tumble)", calibrate(fly(config, profile(sim::ProfileKind::kTumble), 120.0), CalibrationMethod::kEllipsoid, 0.5)},
        {"ellipsoid (24 orientations)",
         calibrate(fly(config, profile(sim::ProfileKind::kOrientations24), 120.0), CalibrationMethod::kEllipsoid, 0.5)},
    };
    double planar_tilted = 0, ellipsoid_tilted = 1e9;
    for (const Row& row : rows) {
      ASSERT_TRUE(row.fit.accepted) << row.name << ": " << row.fit.reason;
      const Calibration& cal = row.fit.record.table;
      const Eigen::Vector3d e = 1000.0 * (cal.hard_iron_G - kHardIron_G);
      const double level = heading_rms_deg(swing, cal), tilted = heading_rms_deg(sweep, cal);
      std::printf("| %.0f deg | %s | %.1f / %.1f / %.1f | %.2f | %.2f |\n", dip, row.name, e.x(), e.y(), e.z(), level, tilted);
      if (std::string(row.name).starts_with("planar")) planar_tilted = tilted;
      if (std::string(row.name) == "ellipsoid (tumble)") ellipsoid_tilted = tilted;
    }
    EXPECT_LT(ellipsoid_tilted, 0.5) << dip;
    EXPECT_GT(planar_tilted, 4.0 * ellipsoid_tilted) << dip;
  }
  std::printf("\n");
}

TEST(Calibrator, ASampleIsKeptOnlyWhenFarEnoughFromThoseHeld) {
  Calibrator c(CalibratorOptions{});
  for (int i = 0; i < 500; ++i) c.add(synthetic(0.01 * i, Eigen::Vector3d(0.25, 0.0, 0.43) + Eigen::Vector3d::Constant(1e-5 * i)));
  EXPECT_EQ(c.sample_count(), 1u);
  c.add(synthetic(6.0, Eigen::Vector3d(-0.25, 0.0, 0.43)));
  EXPECT_EQ(c.sample_count(), 2u);
}

TEST(Calibrator, NoNewSampleForTheTimeoutEndsTheCollectionWithAReason) {
  CalibratorOptions o;
  o.timeout_s = 5.0;
  Calibrator c(o);
  CollectionState state = CollectionState::kCollecting;
  for (int i = 0; i < 1000 && state == CollectionState::kCollecting; ++i) state = c.add(synthetic(0.01 * i, {0.25, 0.0, 0.43}));
  EXPECT_EQ(state, CollectionState::kTimedOut);
  EXPECT_THAT(c.stop_reason(), HasSubstr("no new orientation for 5 s"));
  EXPECT_THAT(c.stop_reason(), HasSubstr("keep turning"));
}

TEST(Calibrator, TheBufferNeverHoldsMoreThanItsCapacity) {
  CalibratorOptions o;
  o.method = CalibrationMethod::kLevel;  // keeps every sample
  Calibrator c(o);
  for (int i = 0; i < 2000; ++i) c.add(synthetic(0.01 * i, {0.25, 0.0, 0.43}));
  EXPECT_EQ(c.sample_count(), Calibrator::kCapacity);
  EXPECT_EQ(c.state(), CollectionState::kFull);
}

TEST(Calibrator, CoverageGrowsAsTheUnitTumbles) {
  const NodeConfig config = installed_config(60.0);
  const Flight f = fly(config, profile(sim::ProfileKind::kTumble), 120.0);
  Calibrator c(CalibratorOptions{});
  double at_10s = 0;
  for (const SensorSample& s : f.samples) {
    c.add(s);
    if (at_10s == 0.0 && s.time_ns >= from_seconds(10.0)) at_10s = c.coverage_pct();
  }
  EXPECT_GT(at_10s, 0.0);
  EXPECT_GT(c.coverage_pct(), at_10s + 20.0);
}

TEST(Calibrator, TooFewSamplesIsRejectedSayingHowMany) {
  Calibrator c(CalibratorOptions{});
  for (int i = 0; i < 20; ++i) {
    const double a = deg_to_rad(18.0 * i);
    c.add(synthetic(i, Eigen::Vector3d(0.25 * std::cos(a), 0.25 * std::sin(a), 0.43 * std::cos(a / 3))));
  }
  const FitResult r = c.fit({});
  EXPECT_FALSE(r.accepted);
  EXPECT_THAT(r.reason, HasSubstr("too few samples (20 < 50)"));
}

TEST(Calibrator, AllSamplesInOnePlaneIsRejectedForTheEllipsoidPointingToPlanarOrATumble) {
  const FitResult r = calibrate(fly(installed_config(60.0), profile(sim::ProfileKind::kSwing), 70.0), CalibrationMethod::kEllipsoid, 0.5);
  EXPECT_FALSE(r.accepted);
  EXPECT_THAT(r.reason, HasSubstr("all samples in one plane: ellipsoid needs tilt; use --method planar or tumble the unit"));
}

TEST(Calibrator, NoPitchMotionIsRejectedAskingToTiltTheNose) {
  // Heading and roll vary, pitch stays level: the field cloud is 3-D but pitch is unexplored.
  const Eigen::Vector3d field = field_ned(0.5, 60.0, 0.0);
  Calibrator c(CalibratorOptions{});
  for (int i = 0; i < 3000; ++i) {
    const double heading = deg_to_rad(7.3 * i), roll = deg_to_rad(60.0 * std::sin(0.05 * i));
    const Eigen::Matrix3d cbn = body_from_ned(heading, 0.0, roll);
    c.add(synthetic(0.1 * i, cbn * field, cbn * Eigen::Vector3d(0, 0, -1)));
  }
  const FitResult r = c.fit({});
  EXPECT_FALSE(r.accepted);
  EXPECT_THAT(r.reason, HasSubstr("too little coverage in pitch"));
  EXPECT_THAT(r.reason, HasSubstr("tilt the nose up and down"));
}

TEST(Calibrator, SamplesContainingNaNAreRejected) {
  const NodeConfig config = installed_config(60.0);
  Flight f = fly(config, profile(sim::ProfileKind::kTumble), 120.0);
  f.samples[3000].mag_G.y() = std::nan("");
  const FitResult r = calibrate(f, CalibrationMethod::kEllipsoid, 0.5);
  EXPECT_FALSE(r.accepted);
  EXPECT_THAT(r.reason, HasSubstr("samples contain NaN"));
}

TEST(Calibrator, AWrongExpectedFieldIsRejectedNamingBothStrengths) {
  const FitResult r = calibrate(fly(installed_config(60.0), profile(sim::ProfileKind::kTumble), 120.0), CalibrationMethod::kEllipsoid, 0.3);
  EXPECT_FALSE(r.accepted);
  EXPECT_THAT(r.reason, HasSubstr("but 300 mG expected"));
}

TEST(Calibrator, ThePlanarMethodRejectsATiltedSwing) {
  const FitResult r = calibrate(fly(installed_config(60.0), tilt_sweep(30.0), 120.0), CalibrationMethod::kPlanar, 0.0);
  EXPECT_FALSE(r.accepted);
  EXPECT_THAT(r.reason, HasSubstr("needs a level swing"));
}

TEST(Calibrator, LevelingFindsTheAccelerometerOffsetAtRest) {
  NodeConfig config = installed_config(60.0);
  config.sim.acc_offset_g = 0.02;  // on every axis: reads 1.1 deg nose up, 1.1 deg left wing down
  const FitResult r = calibrate(fly(config, profile(sim::ProfileKind::kStatic), 10.0), CalibrationMethod::kLevel, 0.0);
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_NEAR(r.record.table.acc_offset_g.x(), 0.02, 0.001);
  EXPECT_NEAR(r.record.table.acc_offset_g.y(), 0.02, 0.001);
  EXPECT_NEAR(r.record.table.acc_offset_g.z(), 0.02, 0.001);
  const auto tilt = heading_math::tilt_from_specific_force(r.record.table.apply_acc(Eigen::Vector3d(0.02, 0.02, -0.98)));
  EXPECT_NEAR(rad_to_deg(tilt.pitch_rad), 0.0, 0.01);
  EXPECT_NEAR(rad_to_deg(tilt.roll_rad), 0.0, 0.01);
  EXPECT_EQ(r.record.acc_method, CalibrationMethod::kLevel);
}

TEST(Calibrator, LevelingRejectsAUnitThatMoved) {
  const FitResult r = calibrate(fly(installed_config(60.0), tilt_sweep(3.0), 10.0), CalibrationMethod::kLevel, 0.0);
  EXPECT_FALSE(r.accepted);
  EXPECT_THAT(r.reason, HasSubstr("moved during leveling"));
}

namespace {
// A magnetometer mounted 3 deg off the accelerometer's axes, on top of the installation's iron.
Eigen::Matrix3d misalignment() {
  return Eigen::AngleAxisd(deg_to_rad(3.0), Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
}
NodeConfig misaligned_config(double dip_deg) {
  NodeConfig c = installed_config(dip_deg);
  const Eigen::Matrix3d s = misalignment() * soft_iron();
  c.sim.soft_iron = {s(0, 0), s(0, 1), s(0, 2), s(1, 0), s(1, 1), s(1, 2), s(2, 0), s(2, 1), s(2, 2)};
  return c;
}
FitResult align(const Flight& f, const CalibrationRecord& base) {
  CalibratorOptions o;
  o.method = CalibrationMethod::kAlignment;
  auto c = std::make_unique<Calibrator>(o);
  for (const SensorSample& s : f.samples) {
    if (c->add(s) != CollectionState::kCollecting) break;
  }
  return c->fit(base);
}
}  // namespace

TEST(Calibrator, AlignmentRecoversTheMagnetometerToAccelerometerRotationFromTheConstantDip) {
  const NodeConfig config = misaligned_config(60.0);
  const Flight tumble = fly(config, profile(sim::ProfileKind::kTumble), 120.0);
  const FitResult iron = calibrate(tumble, CalibrationMethod::kEllipsoid, 0.5);
  ASSERT_TRUE(iron.accepted) << iron.reason;
  const FitResult aligned = align(tumble, iron.record);
  ASSERT_TRUE(aligned.accepted) << aligned.reason;
  // The whole correction must undo the installation: (R_mis * S)^-1.
  const Eigen::Matrix3d total = aligned.record.table.mag_to_acc * aligned.record.table.soft_iron;
  const Eigen::Matrix3d truth = (misalignment() * soft_iron()).inverse();
  const double scale = truth.diagonal().cwiseAbs().mean();
  EXPECT_LT((total - truth).cwiseAbs().maxCoeff() / scale, 0.005) << total << "\n" << truth;
  const double angle_deg = rad_to_deg(Eigen::AngleAxisd(Eigen::Matrix3d(aligned.record.table.mag_to_acc)).angle());
  EXPECT_NEAR(angle_deg, 3.0, 0.2);

  const Flight sweep = fly(config, tilt_sweep(45.0), 60.0);
  const double without = heading_rms_deg(sweep, iron.record.table);
  const double with = heading_rms_deg(sweep, aligned.record.table);
  std::printf("misaligned 3 deg: heading rms %.3f deg after ellipsoid, %.3f deg after alignment\n", without, with);
  EXPECT_GT(without, 1.0);
  EXPECT_LT(with, 0.5);
}

TEST(Calibrator, AlignmentWithoutEnoughTiltIsRejectedAskingForATumble) {
  const NodeConfig config = installed_config(60.0);
  const Flight swing = fly(config, profile(sim::ProfileKind::kSwing), 70.0);
  const FitResult r = align(swing, CalibrationRecord{});
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("too little tilt for alignment"), std::string::npos) << r.reason;
}

// ---- Acceptance relative to the sensor (issue 10 item 5) ----

TEST(Calibrator, TheSensorsNoiseIsMeasuredAndTheAcceptanceFollowsIt) {
  // A MEMS-grade head: 7 mG per axis. A fixed 10 mG limit refused real tumbles of such sensors.
  NodeConfig config = installed_config(60.0);
  config.sim.mag_noise_G = 0.007;
  const Flight tumble = fly(config, profile(sim::ProfileKind::kTumble), 120.0);
  const FitResult r = calibrate(tumble, CalibrationMethod::kEllipsoid, 0.5);
  std::printf("MEMS tumble: noise %.2f mG measured, residual %.2f mG, limit %.2f mG\n", r.quality.noise_mG,
              r.quality.rms_residual_mG, r.quality.residual_limit_mG);
  // Each field is (set - reset) / 2 of two conversions with their own noise: 7 / sqrt(2) per sample.
  EXPECT_NEAR(r.quality.noise_mG, 7.0 / std::sqrt(2.0), 0.5);
  EXPECT_NEAR(r.quality.residual_limit_mG, 3.0 * r.quality.noise_mG + 5.0, 1e-9);
  EXPECT_TRUE(r.accepted) << r.reason;
  const Eigen::Vector3d hard_error_mG = 1e3 * (r.record.table.hard_iron_G - kHardIron_G);
  EXPECT_LT(hard_error_mG.cwiseAbs().maxCoeff(), 3.0);
}

TEST(Calibrator, AFieldThatChangesWithTheUnitsMotionIsStillRefusedForItsResidual) {
  // Smooth data (tiny sample-to-sample noise) whose radius wanders by +/-30 mG as the unit turns:
  // a disturbance moving with the unit. The limit is then 1 % of the field plus 3 x ~0 noise.
  CalibratorOptions o;
  o.method = CalibrationMethod::kEllipsoid;
  auto c = std::make_unique<Calibrator>(o);
  for (int i = 0; i < 12000; ++i) {
    const double t = i * 0.01;
    const Eigen::Matrix3d r = body_from_ned(deg_to_rad(360.0 * t / 41.0), deg_to_rad(80.0 * std::sin(t / 29.0 * 2 * M_PI)),
                                            deg_to_rad(wrap_180(360.0 * t / 17.0)));
    const double radius = 0.5 + 0.03 * std::sin(2 * M_PI * t / 13.0);
    c->add(synthetic(t, r * Eigen::Vector3d(radius, 0, 0), r * Eigen::Vector3d(0, 0, -1)));
  }
  const FitResult fit = c->fit(CalibrationRecord{});
  std::printf("wandering radius: residual %.1f mG, limit %.1f mG, noise %.3f mG\n", fit.quality.rms_residual_mG,
              fit.quality.residual_limit_mG, fit.quality.noise_mG);
  EXPECT_FALSE(fit.accepted);
  EXPECT_THAT(fit.reason, HasSubstr("residual"));
  EXPECT_THAT(fit.reason, HasSubstr("measured noise"));
}

namespace {
NodeConfig mems_misaligned_config(double angle_deg) {
  NodeConfig c;  // the default 12-bit ADC, no iron: what a factory-aligned IMU looks like
  c.sim.mag_noise_G = 0.007;
  c.sim.acc_noise_g = 0.002;
  const Eigen::Matrix3d s = Eigen::AngleAxisd(deg_to_rad(angle_deg), Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  c.sim.soft_iron = {s(0, 0), s(0, 1), s(0, 2), s(1, 0), s(1, 1), s(1, 2), s(2, 0), s(2, 1), s(2, 2)};
  return c;
}
}  // namespace

TEST(Calibrator, AlignmentOfAFactoryAlignedMemsImuFindsItsTwoDegreesNotNineteen) {
  const NodeConfig config = mems_misaligned_config(2.0);
  const Flight tumble = fly(config, profile(sim::ProfileKind::kTumble), 180.0);
  const FitResult iron = calibrate(tumble, CalibrationMethod::kEllipsoid, 0.5);
  ASSERT_TRUE(iron.accepted) << iron.reason;
  const FitResult aligned = align(tumble, iron.record);
  const double angle_deg = rad_to_deg(Eigen::AngleAxisd(Eigen::Matrix3d(aligned.record.table.mag_to_acc)).angle());
  std::printf("2 deg misaligned, 7 mG noise: alignment %s, %.2f deg (%s)\n", aligned.accepted ? "accepted" : "rejected",
              angle_deg, aligned.reason.c_str());
  ASSERT_TRUE(aligned.accepted) << aligned.reason;
  EXPECT_NEAR(angle_deg, 2.0, 0.3);
}


// ---- What real hand-held data has and the simulated tumble has not (issue 10 item 5) ----

namespace {
// The hand jerks the unit sideways for 2 s of every 8 s: a horizontal acceleration of `peak_g`
// (half a sine), which leaves |f| near 1 g at small peaks and tilts "down" by atan(a / g).
Flight with_hand_jerks(Flight f, double peak_g) {
  for (SensorSample& s : f.samples) {
    const double phase_s = std::fmod(to_seconds(s.time_ns), 8.0);
    if (phase_s >= 2.0) continue;
    const Eigen::Vector3d down = -s.acc_g.normalized();
    const Eigen::Vector3d horizontal = (Eigen::Vector3d::UnitX() - down * down.x()).normalized();
    s.acc_g += peak_g * std::sin(M_PI * phase_s / 2.0) * horizontal;
  }
  return f;
}
}  // namespace

TEST(Calibrator, HandJerksDuringTheTumbleNoLongerMakeAFalseMisalignment) {
  // 0.4 g jerks on a quarter of the tumble: plain least squares found 4.97 deg for the true 2 deg
  // (and refused the data for its dip); the 1 g gate and the robust weights find the 2 deg.
  const NodeConfig config = mems_misaligned_config(2.0);
  const Flight tumble = fly(config, profile(sim::ProfileKind::kTumble), 180.0);
  const FitResult iron = calibrate(tumble, CalibrationMethod::kEllipsoid, 0.5);
  ASSERT_TRUE(iron.accepted) << iron.reason;
  const FitResult aligned = align(with_hand_jerks(tumble, 0.4), iron.record);
  std::printf("hand jerks 0.4 g: alignment %s, %.2f deg, %zu samples left out\n", aligned.accepted ? "accepted" : "rejected",
              aligned.quality.misalignment_deg, aligned.quality.left_out_count);
  ASSERT_TRUE(aligned.accepted) << aligned.reason;
  EXPECT_NEAR(aligned.quality.misalignment_deg, 2.0, 0.3);
  EXPECT_GT(aligned.quality.left_out_count, 0u);
}

TEST(Calibrator, AFieldDisturbanceDuringPartOfTheTumbleIsOutvotedByTheRestOfIt) {
  // 300 mG near the unit for 30 s of 180 s: least squares made 3.53 deg of it and refused the
  // data; the samples of the disturbed dip get no weight.
  const NodeConfig config = mems_misaligned_config(2.0);
  const Flight tumble = fly(config, profile(sim::ProfileKind::kTumble), 180.0);
  const FitResult iron = calibrate(tumble, CalibrationMethod::kEllipsoid, 0.5);
  ASSERT_TRUE(iron.accepted) << iron.reason;
  Flight disturbed = tumble;
  for (SensorSample& s : disturbed.samples) {
    const double t = to_seconds(s.time_ns);
    if (t > 60.0 && t < 90.0) s.mag_G += Eigen::Vector3d(0.18, 0.18, -0.15);
  }
  const FitResult aligned = align(disturbed, iron.record);
  std::printf("300 mG for 30 s: alignment %s, %.2f deg, %zu samples left out\n", aligned.accepted ? "accepted" : "rejected",
              aligned.quality.misalignment_deg, aligned.quality.left_out_count);
  ASSERT_TRUE(aligned.accepted) << aligned.reason;
  EXPECT_NEAR(aligned.quality.misalignment_deg, 2.0, 0.3);
}

TEST(Calibrator, ATrueTwentyFiveDegreeMisalignmentIsStillRefusedAsImplausible) {
  const NodeConfig config = mems_misaligned_config(25.0);
  const Flight tumble = fly(config, profile(sim::ProfileKind::kTumble), 180.0);
  const FitResult iron = calibrate(tumble, CalibrationMethod::kEllipsoid, 0.5);
  ASSERT_TRUE(iron.accepted) << iron.reason;
  const FitResult aligned = align(tumble, iron.record);
  EXPECT_FALSE(aligned.accepted);
  EXPECT_NEAR(aligned.quality.misalignment_deg, 25.0, 0.5);  // found, and refused for its size
  EXPECT_THAT(aligned.reason, HasSubstr("deg is implausible for a mounted unit"));
  EXPECT_THAT(aligned.reason, HasSubstr("implausible"));
}

TEST(Calibrator, AlignmentWithoutAnIronCalibrationIsRefusedAskingForTheEllipsoidFirst) {
  // Uncorrected iron bends every field direction with the attitude, and the fit takes it for a
  // rotation: the refusal says what to run first.
  const NodeConfig config = mems_misaligned_config(2.0);
  const Flight tumble = fly(config, profile(sim::ProfileKind::kTumble), 180.0);
  const FitResult aligned = align(tumble, CalibrationRecord{});
  EXPECT_FALSE(aligned.accepted);
  EXPECT_THAT(aligned.reason, HasSubstr("run --method ellipsoid"));
}

TEST(Calibrator, ADipThatDisagreesOnMostOfTheTumbleIsRefused) {
  // Hand jerks of 0.15 g (|f| within the 1 g gate) through the whole tumble: no majority agrees.
  const NodeConfig config = mems_misaligned_config(2.0);
  const Flight tumble = fly(config, profile(sim::ProfileKind::kTumble), 180.0);
  const FitResult iron = calibrate(tumble, CalibrationMethod::kEllipsoid, 0.5);
  ASSERT_TRUE(iron.accepted) << iron.reason;
  Flight shaken = tumble;
  for (SensorSample& s : shaken.samples) {
    const double t = to_seconds(s.time_ns);
    const Eigen::Vector3d down = -s.acc_g.normalized();
    const Eigen::Vector3d horizontal = (Eigen::Vector3d::UnitY() - down * down.y()).normalized();
    s.acc_g += 0.15 * std::sin(2.0 * M_PI * t / 3.1) * horizontal;
  }
  const FitResult aligned = align(shaken, iron.record);
  std::printf("shaken throughout: %s (%s)\n", aligned.accepted ? "accepted" : "rejected", aligned.reason.c_str());
  EXPECT_FALSE(aligned.accepted);
}

// ---- Saturated conversions (issue 10 item 5: 400/-350/250 mG of hard iron on the default ADC) ----

TEST(Calibrator, SamplesAcquisitionFlagsSaturatedAreLeftOutCountedAndTheFitIsAccepted) {
  // The default head: 12 bits over +/-800 mG (the note's design). 400 mG of hard iron on x plus
  // a 500 mG field reaches 900 mG: a quarter of the tumble clips at a rail.
  NodeConfig config;
  config.sim.hard_iron_G = {kHardIron_G.x(), kHardIron_G.y(), kHardIron_G.z()};
  const Flight tumble = fly(config, profile(sim::ProfileKind::kTumble), 120.0);
  CalibratorOptions o;
  o.expected_field_G = 0.5;
  auto c = std::make_unique<Calibrator>(o);
  std::size_t flagged = 0;
  for (const SensorSample& s : tumble.samples) {
    flagged += (s.flags & flag::kMagSaturated) != 0 ? 1 : 0;
    c->add(s);
  }
  ASSERT_GT(flagged, tumble.samples.size() / 10);  // the case is real: the rails are reached
  EXPECT_EQ(c->saturated_count(), flagged);
  const FitResult r = c->fit(CalibrationRecord{});
  std::printf("default ADC, 400/-350/250 mG: %zu saturated left out, residual %.2f mG, coverage %.0f %%\n", c->saturated_count(),
              r.quality.rms_residual_mG, r.quality.coverage_pct);
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_LT(1e3 * (r.record.table.hard_iron_G - kHardIron_G).cwiseAbs().maxCoeff(), 2.0);

  // The cause of the old refusal: the same samples with their flags dropped (what calibrate read
  // from a file before it read the flags column) put the clipped fields into the fit.
  auto blind = std::make_unique<Calibrator>(o);
  for (SensorSample s : tumble.samples) {
    s.flags = 0;
    blind->add(s);
  }
  const FitResult refused = blind->fit(CalibrationRecord{});
  std::printf("the same with the flags dropped: residual %.2f mG, %s\n", refused.quality.rms_residual_mG,
              refused.accepted ? "accepted" : "rejected");
  EXPECT_FALSE(refused.accepted);
  EXPECT_EQ(refused.rejection, FitRejection::kHighResidual);
}
