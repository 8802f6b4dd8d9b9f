// geomagnetic_monitor: declination and true heading, blackout and caution zones, the
// magnetic-disturbance checks, when the model is evaluated again, and its wiring in the node.
#include <gtest/gtest.h>

#include <random>

#include <cmath>

#include "components/accel_monitor/accel_monitor.hpp"
#include "components/geomagnetic_monitor/geomagnetic_monitor.hpp"
#include "topology/node_topology/node_topology.hpp"
#include "interfaces/frames.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "platform/sim/sim_clock.hpp"

using namespace strapdown;

namespace {

const GeomagneticModel& model() {
  static const std::unique_ptr<GeomagneticModel> m = [] {
    GeomagneticModel::LoadResult r = GeomagneticModel::load("wmm2025", {std::string(STRAPDOWN_BINARY_DIR) + "/magnetic"});
    if (!r.model) ADD_FAILURE() << r.error;
    return std::move(r.model);
  }();
  return *m;
}

class MovablePosition final : public PositionPort {
 public:
  PositionFix fix{};
  bool latest(PositionFix& out) override {
    if (!fix.valid) return false;
    out = fix;
    return true;
  }
};

PositionFix at(double lat, double lon, double year = 2026.0, double alt_m = 0.0) {
  return {lat, lon, alt_m, year, true};
}

// attitude_heading -> geomagnetic_monitor -> accel_monitor on hand-made samples.
// The identity table, but marked calibrated: the field checks judge only a calibrated field.
class CalibratedIdentity final : public CalibrationSource {
 public:
  explicit CalibratedIdentity(bool calibrated) { table_.calibrated = calibrated; }
  const Calibration& active() const override { return table_; }

 private:
  Calibration table_{};
};

NodeConfig per_sample(NodeConfig c) {
  c.attitude.filter_tau_s = 0.0;  // hand-made samples: each one stands for itself
  return c;
}

struct Chain {
  NodeConfig config;
  CalibratedIdentity calibration;
  SampleQueue samples;
  SolutionQueue a, b, c;
  MovablePosition position;
  AttitudeHeading attitude{config.attitude, calibration, samples, a};
  GeomagneticMonitor geomagnetic;
  AccelMonitor accel{config.monitor, config.attitude, b, c};
  TimeNs time_ns = 0;

  explicit Chain(const PositionFix& fix, const GeomagneticModel* m = &model(), const NodeConfig& cfg = NodeConfig{},
                 bool calibrated = true)
      : config(per_sample(cfg)), calibration(calibrated),
        geomagnetic(config.geomagnetic, config.monitor, config.attitude, m, &position, a, b) {
    position.fix = fix;
  }
  // The Earth field at the current position (NED, gauss), as the model gives it.
  Eigen::Vector3d model_field_G() const {
    const PositionFix& p = position.fix;
    const GeomagneticField f = model().evaluate(p.decimal_year, p.lat_deg, p.lon_deg, p.alt_m);
    return Eigen::Vector3d(f.X_nT, f.Y_nT, f.Z_nT) * 1e-5;
  }
  // One sample of a body at this true heading and attitude in the field `ned_G`.
  AttitudeSolution step(double true_heading_deg, const Eigen::Vector3d& ned_G, double pitch_deg = 0.0,
                        double roll_deg = 0.0, double acc_scale = 1.0) {
    const Eigen::Matrix3d c_bn = body_from_ned(deg_to_rad(true_heading_deg), deg_to_rad(pitch_deg), deg_to_rad(roll_deg));
    SensorSample s;
    s.time_ns = time_ns;
    s.mag_G = c_bn * ned_G;
    s.acc_g = acc_scale * (c_bn * Eigen::Vector3d(0, 0, -1));
    AttitudeSolution solution = attitude.solve(s);
    geomagnetic.assess(solution);
    accel.assess(solution);
    time_ns += 10 * kNsPerMs;
    return solution;
  }
  AttitudeSolution step(double true_heading_deg) { return step(true_heading_deg, model_field_G()); }
  // Held still at this attitude and field for `seconds`: the rates see no rotation any more.
  AttitudeSolution hold(double true_heading_deg, const Eigen::Vector3d& ned_G, double pitch_deg, double roll_deg,
                        double seconds = 1.5) {
    AttitudeSolution s;
    for (int i = 0; i < static_cast<int>(seconds * 100); ++i) s = step(true_heading_deg, ned_G, pitch_deg, roll_deg);
    return s;
  }
  AttitudeSolution settle(double true_heading_deg, double seconds = 3.0) {
    AttitudeSolution s;
    for (int i = 0; i < static_cast<int>(seconds * 100); ++i) s = step(true_heading_deg);
    return s;
  }
};

// The same field turned `ddip_deg` further below the horizon, strength kept.
Eigen::Vector3d with_dip_changed(const Eigen::Vector3d& ned, double ddip_deg) {
  const double h = std::hypot(ned.x(), ned.y()), dip = std::atan2(ned.z(), h) + deg_to_rad(ddip_deg);
  const double n = ned.norm(), azimuth = std::atan2(ned.y(), ned.x());
  return {n * std::cos(dip) * std::cos(azimuth), n * std::cos(dip) * std::sin(azimuth), n * std::sin(dip)};
}

}  // namespace

TEST(GeomagneticMonitor, WithoutAPositionTheTrueHeadingIsUnavailableAndTheFieldIsNotJudged) {
  Chain chain(PositionFix{});  // no fix
  const Eigen::Vector3d odd_field(0.1, 0.0, 0.9);  // nothing like the Earth's anywhere
  AttitudeSolution s;
  for (int i = 0; i < 300; ++i) s = chain.step(30.0, odd_field);
  EXPECT_TRUE(s.flags & flag::kNoPosition);
  EXPECT_FALSE(s.flags & (flag::kMagDisturbance | flag::kBlackout | flag::kCaution | flag::kModelExpired));
  EXPECT_TRUE(s.heading_valid);
  EXPECT_FALSE(s.heading_true_valid);
  EXPECT_EQ(s.declination_deg, 0.0);
  EXPECT_FALSE(chain.geomagnetic.has_reference());
}

TEST(GeomagneticMonitor, WithoutAModelThePositionAloneGivesNoTrueHeading) {
  Chain chain(at(45.4, -75.7), nullptr);
  const AttitudeSolution s = chain.settle(30.0);
  EXPECT_TRUE(s.flags & flag::kNoPosition);
  EXPECT_FALSE(s.heading_true_valid);
}

TEST(GeomagneticMonitor, TrueHeadingIsMagneticPlusEastPositiveDeclination) {
  struct Place {
    double lat, lon, true_heading;
  };
  // Christchurch (D ~ +24.6), Ottawa (D ~ -12.6), Cape Town (D ~ -26.5): both signs, both hemispheres.
  for (const Place& p : {Place{-43.5, 172.6, 100.0}, Place{45.4, -75.7, 200.0}, Place{-33.9, 18.4, 300.0}}) {
    Chain chain(at(p.lat, p.lon));
    const AttitudeSolution s = chain.settle(p.true_heading);
    const GeomagneticField f = model().evaluate(2026.0, p.lat, p.lon, 0.0);
    EXPECT_NEAR(s.declination_deg, f.declination_deg, 1e-9);
    EXPECT_NEAR(s.heading_mag_deg, wrap_360(p.true_heading - f.declination_deg), 1e-6);
    EXPECT_NEAR(s.heading_true_deg, p.true_heading, 1e-6) << p.lat << "," << p.lon;
    EXPECT_FALSE(s.flags & flag::kNoPosition);
    EXPECT_TRUE(s.heading_true_valid);
    EXPECT_TRUE(s.heading_valid);
  }
}

TEST(GeomagneticMonitor, TrueHeadingWrapsIntoZeroTo360) {
  Chain east(at(-43.5, 172.6));  // D ~ +24.6: a magnetic 350 is a true ~15
  EXPECT_NEAR(east.settle(5.0).heading_true_deg, 5.0, 1e-6);
  Chain west(at(45.4, -75.7));   // D ~ -12.6: a magnetic 5 is a true ~352
  const AttitudeSolution s = west.settle(355.0);
  EXPECT_NEAR(s.heading_true_deg, 355.0, 1e-6);
  EXPECT_GE(s.heading_true_deg, 0.0);
  EXPECT_LT(s.heading_true_deg, 360.0);
}

TEST(GeomagneticMonitor, BlackoutNearTheMagneticPolesMakesBothHeadingsInvalid) {
  for (const PositionFix& pole : {at(85.0, 140.0), at(-64.0, 137.0)}) {
    ASSERT_LT(model().evaluate(pole.decimal_year, pole.lat_deg, pole.lon_deg, 0).H_nT, 2000.0);
    Chain chain(pole);
    const AttitudeSolution s = chain.settle(45.0);
    EXPECT_TRUE(s.flags & flag::kBlackout) << pole.lat_deg;
    EXPECT_FALSE(s.flags & flag::kCaution);
    EXPECT_FALSE(s.heading_valid);
    EXPECT_FALSE(s.heading_true_valid);
  }
}

TEST(GeomagneticMonitor, CautionZoneIsFlaggedButTheHeadingStaysValid) {
  for (const PositionFix& place : {at(78.0, -100.0), at(-70.0, 140.0)}) {
    const double h = model().evaluate(place.decimal_year, place.lat_deg, place.lon_deg, 0).H_nT;
    ASSERT_GT(h, 2000.0);
    ASSERT_LT(h, 6000.0);
    Chain chain(place);
    const AttitudeSolution s = chain.settle(45.0);
    EXPECT_TRUE(s.flags & flag::kCaution) << place.lat_deg;
    EXPECT_FALSE(s.flags & flag::kBlackout);
    EXPECT_TRUE(s.heading_valid);
    EXPECT_TRUE(s.heading_true_valid);
  }
}

TEST(GeomagneticMonitor, OrdinaryPlacesRaiseNoFieldFlag) {
  for (const PositionFix& place : {at(45.4, -75.7), at(0.0, 120.0), at(-43.5, 172.6), at(80.0, 0.0)}) {
    Chain chain(place);
    const AttitudeSolution s = chain.settle(123.0);
    EXPECT_FALSE(s.flags & (flag::kBlackout | flag::kCaution | flag::kMagDisturbance | flag::kModelExpired))
        << place.lat_deg << ": flags " << s.flags;
  }
}

TEST(GeomagneticMonitor, FieldStrengthMoreThanEightPercentFromTheModelIsADisturbance) {
  Chain chain(at(45.4, -75.7));
  chain.settle(10.0);
  EXPECT_FALSE(chain.step(10.0, 1.07 * chain.model_field_G()).flags & flag::kMagDisturbance);
  EXPECT_FALSE(chain.step(10.0, 0.93 * chain.model_field_G()).flags & flag::kMagDisturbance);
  EXPECT_TRUE(chain.step(10.0, 1.09 * chain.model_field_G()).flags & flag::kMagDisturbance);
  EXPECT_TRUE(chain.step(10.0, 0.91 * chain.model_field_G()).flags & flag::kMagDisturbance);
}

TEST(GeomagneticMonitor, DipMoreThanThreeDegreesFromTheModelIsADisturbance) {
  Chain chain(at(-43.5, 172.6));  // southern hemisphere: the field points up
  chain.settle(10.0);
  const Eigen::Vector3d f = chain.model_field_G();
  EXPECT_FALSE(chain.hold(10.0, with_dip_changed(f, 2.5), 10.0, -20.0).flags & flag::kMagDisturbance);
  EXPECT_FALSE(chain.hold(10.0, with_dip_changed(f, -2.5), -15.0, 25.0).flags & flag::kMagDisturbance);
  EXPECT_TRUE(chain.hold(10.0, with_dip_changed(f, 3.5), 10.0, -20.0).flags & flag::kMagDisturbance);
  EXPECT_TRUE(chain.hold(10.0, with_dip_changed(f, -3.5), -15.0, 25.0).flags & flag::kMagDisturbance);
}

TEST(GeomagneticMonitor, TheDipIsJudgedOnHeadingRateNoiseThatUsedToSwitchTheCheckOff) {
  // Heading noise of 0.4 deg per sample (a MEMS head at a high dip) made the
  // old two-point rate exceed the turn threshold and so skipped the dip check; the least-squares
  // rate stays quiet and the dip is judged.
  Chain chain(at(45.4, -75.7));
  chain.settle(10.0);
  const Eigen::Vector3d tilted = with_dip_changed(chain.model_field_G(), 5.0);
  std::mt19937 rng(5);
  std::normal_distribution<double> wobble(0.0, 0.4);
  chain.hold(10.0, tilted, 0.0, 0.0, 1.0);  // the step into the tilted field is a rotation: let it pass
  int flagged = 0;
  for (int i = 0; i < 300; ++i) flagged += (chain.step(10.0 + wobble(rng), tilted).flags & flag::kMagDisturbance) ? 1 : 0;
  EXPECT_GT(flagged, 290);  // the old rate: 1.1 deg/s of noise, the check off on ~18 % of the samples
}

TEST(GeomagneticMonitor, AnUncalibratedFieldIsNotJudgedTheUncalibratedFlagSaysWhy) {
  // A real uncalibrated head read 425-448 mG against a 498 mG model: a false alarm on 94 % of
  // undisturbed samples. Without a calibration there is nothing to compare with the model.
  Chain chain(at(45.4, -75.7), &model(), NodeConfig{}, false);
  AttitudeSolution s;
  for (int i = 0; i < 400; ++i) s = chain.step(10.0, 0.87 * chain.model_field_G());
  EXPECT_TRUE(s.flags & flag::kUncalibrated);
  EXPECT_FALSE(s.flags & flag::kMagDisturbance);
  EXPECT_TRUE(s.heading_valid);
}

TEST(GeomagneticMonitor, DipIsNotJudgedWhileTheTiltReferenceIsAccelerated) {
  Chain chain(at(45.4, -75.7));
  chain.settle(10.0);
  const Eigen::Vector3d tilted = with_dip_changed(chain.model_field_G(), 5.0);
  AttitudeSolution s;
  for (int i = 0; i < 50; ++i) {  // 0.5 s at 1.2 g: a pull-up
    s = chain.step(10.0, tilted, 0.0, 0.0, 1.2);
    ASSERT_FALSE(s.flags & flag::kMagDisturbance) << i;
  }
  EXPECT_TRUE(s.flags & flag::kAccelGate);  // accel_monitor's own flag names the cause
}

TEST(GeomagneticMonitor, ThresholdsComeFromTheConfig) {
  NodeConfig config;
  config.geomagnetic.field_strength_tolerance_pct = 3.0;
  Chain chain(at(45.4, -75.7), &model(), config);
  chain.settle(10.0);
  EXPECT_TRUE(chain.step(10.0, 1.04 * chain.model_field_G()).flags & flag::kMagDisturbance);
}

TEST(GeomagneticMonitor, ADisturbanceInvalidatesTheHeadingUntilTheHoldTimeHasPassed) {
  Chain chain(at(45.4, -75.7));
  chain.settle(10.0);
  AttitudeSolution s;
  for (int i = 0; i < 100; ++i) s = chain.step(10.0, 1.2 * chain.model_field_G());  // 1 s of disturbance
  EXPECT_FALSE(s.heading_valid);
  EXPECT_FALSE(s.heading_true_valid);
  int invalid_after = 0;
  for (int i = 0; i < 300; ++i) {
    s = chain.step(10.0);
    if (!s.heading_valid) ++invalid_after;
  }
  EXPECT_NEAR(invalid_after, 200, 2);  // hold_time_s = 2 at 100 Hz
  EXPECT_TRUE(s.heading_valid);
}

TEST(GeomagneticMonitor, ModelExpiredOutsideItsWindowYetTheTrueHeadingIsStillGiven) {
  for (double year : {2024.5, 2030.5}) {
    Chain chain(at(45.4, -75.7, year));
    const AttitudeSolution s = chain.settle(77.0);
    EXPECT_TRUE(s.flags & flag::kModelExpired) << year;
    EXPECT_TRUE(s.heading_true_valid);
    EXPECT_NEAR(s.heading_true_deg, 77.0, 1e-6);
  }
  Chain chain(at(45.4, -75.7, 2029.9));
  EXPECT_FALSE(chain.settle(77.0).flags & flag::kModelExpired);
}

TEST(GeomagneticMonitor, EvaluatesAgainOnlyAfterMovingFurtherThanTheConfiguredDistance) {
  Chain chain(at(45.0, -75.0));
  chain.settle(0.0, 1.0);
  EXPECT_EQ(chain.geomagnetic.counters().evaluation_count, 1);
  chain.position.fix.lat_deg += 500.0 / 111195.0;  // 500 m north
  chain.settle(0.0, 1.0);
  EXPECT_EQ(chain.geomagnetic.counters().evaluation_count, 1);
  chain.position.fix.lat_deg += 600.0 / 111195.0;  // 1100 m from the reference
  chain.step(0.0);
  EXPECT_EQ(chain.geomagnetic.counters().evaluation_count, 2);
  chain.position.fix.alt_m += 1500.0;  // a climb is a move too
  chain.step(0.0);
  EXPECT_EQ(chain.geomagnetic.counters().evaluation_count, 3);
}

TEST(GeomagneticMonitor, EvaluatesAgainOnceAPeriodWhenStandingStill) {
  Chain chain(at(45.0, -75.0));
  chain.settle(0.0, 185.0);
  EXPECT_EQ(chain.geomagnetic.counters().evaluation_count, 4);  // t = 0, 60, 120, 180 s
}

TEST(GeomagneticMonitor, LosingThePositionWithdrawsTheTrueHeading) {
  Chain chain(at(45.0, -75.0));
  EXPECT_TRUE(chain.settle(0.0).heading_true_valid);
  chain.position.fix.valid = false;
  const AttitudeSolution s = chain.step(0.0);
  EXPECT_TRUE(s.flags & flag::kNoPosition);
  EXPECT_FALSE(s.heading_true_valid);
  EXPECT_TRUE(s.heading_valid);
}

TEST(GeomagneticMonitor, DistanceIsTheGreatCircleDistanceWithTheHeightChange) {
  EXPECT_NEAR(distance_m(at(0, 0), at(1, 0)), 111195.0, 100.0);
  EXPECT_NEAR(distance_m(at(60, 10), at(60, 11)), 55597.0, 100.0);
  EXPECT_NEAR(distance_m(at(10, 10), at(10, 10, 2026, 3000.0)), 3000.0, 1e-6);
  EXPECT_NEAR(distance_m(at(0, 179.9), at(0, -179.9)), 22239.0, 50.0);
}

TEST(GeomagneticMonitor, NewConfigKeysAreRangeChecked) {
  EXPECT_TRUE(parse_config("[position]\nsource = \"config\"\nlat_deg = -43.5\nlon_deg = 172.6\nalt_m = 1000.0\n"
                           "decimal_year = 2027.5\n[geomagnetic]\nmodel_name = \"igrf13\"\n", "t").config);
  for (const char* bad : {"[position]\nlat_deg = 91.0\n", "[position]\nsource = \"gps\"\n",
                          "[position]\ndecimal_year = 1500.0\n", "[geomagnetic]\nblackout_H_nT = 7000.0\n",
                          "[geomagnetic]\ndip_tolerance_deg = 0.0\n", "[geomagnetic]\nmodel_name = \"a/b\"\n",
                          "[geomagnetic]\nrecompute_period_s = 0.0\n"}) {
    const ConfigResult r = parse_config(bad, "t");
    EXPECT_FALSE(r.config) << bad;
    ASSERT_FALSE(r.errors.empty()) << bad;
    const std::string key = std::string(bad).substr(std::string(bad).find('\n') + 1, 8);
    EXPECT_NE(r.errors[0].find(key.substr(0, key.find(' '))), std::string::npos) << r.errors[0];
  }
}

TEST(GeomagneticMonitor, TheNodeRunsItBetweenAttitudeAndAccelMonitorWithoutLoadingTheModelAgain) {
  const GeomagneticModel& m = model();
  const long loads = GeomagneticModel::load_count();
  NodeConfig config;
  config.position = {PositionSource::kConfig, -33.9, 18.4, 0.0, 2026.0};
  const GeomagneticField f = m.evaluate(2026.0, -33.9, 18.4, 0.0);
  const Eigen::Vector3d ned = Eigen::Vector3d(f.X_nT, f.Y_nT, f.Z_nT) * 1e-5;
  std::vector<SensorSample> samples;
  for (int i = 0; i < 13000; ++i) {  // 130 s at 100 Hz, true heading 250
    SensorSample s;
    s.time_ns = i * 10 * kNsPerMs;
    s.mag_G = body_from_ned(deg_to_rad(250.0), 0, 0) * ned + Eigen::Vector3d::Constant((i % 2) * 1e-9);
    s.acc_g += Eigen::Vector3d::Constant((i % 2) * 1e-9);  // a live sensor dithers; a constant one would be stuck
    samples.push_back(s);
  }
  RecordedSamplePort recording(samples);
  SimClock schedule, timer;
  TopologyPorts ports;
  ports.recording = &recording;
  ports.schedule = &schedule;
  ports.timer = &timer;
  ports.geomagnetic_model = &m;
  NodeTopology node(config, ports);
  for (const SensorSample& s : samples) {
    schedule.set_ns(s.time_ns);
    node.executive().run_frame(s.time_ns);
  }
  const AttitudeSolution& last = node.latest();
  EXPECT_NEAR(last.heading_true_deg, 250.0, 1e-5);
  EXPECT_NEAR(last.declination_deg, f.declination_deg, 1e-9);
  EXPECT_TRUE(last.heading_true_valid) << "flags " << last.flags;
  EXPECT_EQ(node.geomagnetic_monitor().counters().evaluation_count, 3);  // t = 0, 60, 120 s
  EXPECT_EQ(GeomagneticModel::load_count(), loads);
}
