#include "components/sensor_acquisition/sensor_acquisition.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

using namespace strapdown;

namespace {

struct Rig {
  NodeConfig config;
  MeasurementQueue raw;
  SampleQueue out;
  SensorAcquisition acq{config.mag, config.acc, config.temp, config.attitude, &raw, nullptr, out};
  double counts_per_G = mag_counts_per_gauss(config.mag);
  double counts_per_g = 1.0 / acc_g_per_count(config.acc);
  int frame = 0;

  SetResetMeasurement measurement(Eigen::Vector3d field_G, Eigen::Vector3d acc_g = {0, 0, -1}) {
    SetResetMeasurement m;
    m.field_counts = (field_G * counts_per_G).array().round().matrix();
    for (int a = 0; a < 3; ++a) {
      const auto i = static_cast<std::size_t>(a);
      m.set_frame.mag_counts[i] = static_cast<std::int32_t>(m.field_counts[a] + 10);
      m.reset_frame.mag_counts[i] = static_cast<std::int32_t>(-m.field_counts[a] + 10);
      m.set_frame.acc_counts[i] = m.reset_frame.acc_counts[i] = static_cast<std::int32_t>(std::lround(acc_g[a] * counts_per_g));
    }
    m.set_frame.temp_counts = m.reset_frame.temp_counts = 320;  // 20 degC
    return m;
  }
  SensorSample feed(const SetResetMeasurement& m) {
    raw.push(m);
    acq.run({static_cast<std::uint64_t>(frame), frame * 10 * kNsPerMs, 0.01});
    ++frame;
    SensorSample s;
    EXPECT_TRUE(out.pop(s));
    return s;
  }
};

struct PhysicalRig {
  class Port final : public PhysicalSamplePort {
   public:
    bool read(SensorSample& out) override {
      if (!have) return false;
      out = next;
      have = false;
      return true;
    }
    SensorSample next;
    bool have = false;
  } port;
  NodeConfig config;
  SampleQueue out;
  SensorAcquisition acq{config.mag, config.acc, config.temp, config.attitude, nullptr, &port, out};
  SensorSample feed(Eigen::Vector3d mag, Eigen::Vector3d acc = {0, 0, -1}, double temp = 20.0) {
    port.next = SensorSample{};
    port.next.mag_G = mag;
    port.next.acc_g = acc;
    port.next.temp_C = temp;
    port.have = true;
    acq.run({0, 0, 0.01});
    SensorSample s;
    EXPECT_TRUE(out.pop(s));
    return s;
  }
};

}  // namespace

TEST(SensorAcquisition, ConvertsCountsToGaussGAndDegreesC) {
  Rig r;
  const SensorSample s = r.feed(r.measurement({0.2, -0.1, 0.4}, {0.5, 0, -0.866}));
  EXPECT_NEAR(s.mag_G.x(), 0.2, 0.5 / r.counts_per_G);
  EXPECT_NEAR(s.mag_G.z(), 0.4, 0.5 / r.counts_per_G);
  EXPECT_NEAR(s.acc_g.x(), 0.5, 1e-4);
  EXPECT_NEAR(s.temp_C, 20.0, 1e-12);
  EXPECT_EQ(s.flags, 0u);
}

TEST(SensorAcquisition, CorrectsTheMatchedSensitivityTempco) {
  Rig r;
  SetResetMeasurement m = r.measurement({0.3, 0, 0});
  // At 40 degC the bridge reads 6 % low; acquisition knows it from the temperature sensor.
  m.field_counts *= 1.0 + r.config.mag.sensitivity_tempco_per_C * 20.0;
  m.set_frame.temp_counts = m.reset_frame.temp_counts = 640;
  EXPECT_NEAR(r.feed(m).mag_G.x(), 0.3, 1e-3);
}

TEST(SensorAcquisition, CountAtTheRailIsFlaggedSaturated) {
  Rig r;
  SetResetMeasurement m = r.measurement({0.2, 0, 0.4});
  m.set_frame.mag_counts[1] = 2047;
  EXPECT_TRUE(r.feed(m).flags & flag::kMagSaturated);
  m = r.measurement({0.2, 0, 0.4});
  m.reset_frame.mag_counts[2] = -2047;  // within the margin of the negative rail
  EXPECT_TRUE(r.feed(m).flags & flag::kMagSaturated);
  m = r.measurement({0.2, 0, 0.4});
  m.set_frame.acc_counts[0] = 32767;
  const SensorSample s = r.feed(m);
  EXPECT_TRUE(s.flags & flag::kAccSaturated);
  EXPECT_FALSE(s.flags & flag::kMagSaturated);
}

TEST(SensorAcquisition, RepeatedIdenticalCountsAreFlaggedStuckAfterTheLimit) {
  Rig r;
  const SetResetMeasurement m = r.measurement({0.2, 0.1, 0.4});
  for (int i = 1; i < r.config.mag.stuck_count; ++i) EXPECT_FALSE(r.feed(m).flags & flag::kMagStuck) << i;
  const SensorSample s = r.feed(m);
  EXPECT_TRUE(s.flags & flag::kMagStuck);
  EXPECT_TRUE(s.flags & flag::kAccStuck);
  // A change releases it.
  EXPECT_FALSE(r.feed(r.measurement({0.21, 0.11, 0.41}, {0.01, 0.01, -0.99})).flags & (flag::kMagStuck | flag::kAccStuck));
}

TEST(SensorAcquisition, OneQuietAxisIsNotStuckWhileTheOthersMove) {
  Rig r;
  for (int i = 0; i < 3 * r.config.mag.stuck_count; ++i) {
    const double wiggle = 1e-3 * (i % 3);
    const SensorSample s = r.feed(r.measurement({0.2 + wiggle, 0.1 - wiggle, 0.4}, {wiggle, -wiggle, -1}));
    ASSERT_FALSE(s.flags & (flag::kMagStuck | flag::kAccStuck)) << i;
  }
}

TEST(SensorAcquisition, ImpossibleFieldOrAccelerationIsOutOfRange) {
  PhysicalRig r;
  EXPECT_TRUE(r.feed({1.2, 0, 0}).flags & flag::kMagOutOfRange);
  EXPECT_TRUE(r.feed({0.05, 0, 0.05}).flags & flag::kMagOutOfRange);  // no Earth field is that weak
  EXPECT_TRUE(r.feed({0.2, 0, 0.4}, {0, 0, -2.5}).flags & flag::kAccOutOfRange);
  EXPECT_EQ(r.feed({0.2, 0.01, 0.4}, {0, 0.01, -1}).flags & (flag::kMagOutOfRange | flag::kAccOutOfRange), 0u);
}

TEST(SensorAcquisition, NanAndInfinityAreFlaggedPerSensor) {
  PhysicalRig r;
  SensorSample s = r.feed({NAN, 0, 0.4});
  EXPECT_TRUE(s.flags & flag::kMagNotFinite);
  EXPECT_FALSE(s.flags & flag::kAccNotFinite);
  s = r.feed({0.2, 0, 0.4}, {0, INFINITY, -1});
  EXPECT_TRUE(s.flags & flag::kAccNotFinite);
  EXPECT_FALSE(s.flags & flag::kMagNotFinite);
  EXPECT_TRUE(r.feed({0.2, 0, 0.4}, {0, 0, -1}, NAN).flags & flag::kTempInvalid);
}

TEST(SensorAcquisition, TemperatureOutsideTheSensorRangeIsInvalid) {
  PhysicalRig r;
  EXPECT_TRUE(r.feed({0.2, 0, 0.4}, {0, 0, -1}, 130.0).flags & flag::kTempInvalid);
  EXPECT_TRUE(r.feed({0.2, 0, 0.41}, {0, 0, -1}, -60.0).flags & flag::kTempInvalid);
}

TEST(SensorAcquisition, NoSampleThisFrameIsSentFlaggedNeverAsFresh) {
  Rig r;
  r.feed(r.measurement({0.2, 0, 0.4}));
  r.acq.run({5, 50 * kNsPerMs, 0.01});
  SensorSample s;
  ASSERT_TRUE(r.out.pop(s));
  EXPECT_TRUE(s.flags & flag::kNoSample);
  EXPECT_EQ(s.time_ns, 50 * kNsPerMs);
  EXPECT_EQ(r.acq.counters().missed_sample_count, 1u);
}

TEST(SensorAcquisition, UpstreamStrapFaultMakesEveryMagneticOutputInvalid) {
  Rig r;
  SetResetMeasurement m;
  m.flags = flag::kStrapFault;
  EXPECT_TRUE(r.feed(m).flags & flag::kStrapFault);
  m.flags = flag::kAdcFault;
  const SensorSample s = r.feed(m);
  EXPECT_TRUE(s.flags & flag::kAdcFault);
  EXPECT_TRUE(s.flags & flag::kAttitudeInvalidating);  // no tilt either: the ADC gave nothing
  EXPECT_TRUE(s.flags & flag::kTempInvalid);
}

// ---- Rate gyro (issue 10): the same four checks, each its own flag -------------------------------

namespace {
struct GyroRig : Rig {
  GyroRig() { config.gyro.present = true; }
  double counts_per_dps = 1.0 / gyro_dps_per_count(NodeConfig{}.gyro);
  NodeConfig gyro_config = with_gyro();
  SensorAcquisition gyro_acq{gyro_config.mag, gyro_config.acc, gyro_config.temp, gyro_config.attitude, &raw, nullptr, out,
                             nullptr, gyro_config.gyro};
  static NodeConfig with_gyro() {
    NodeConfig c;
    c.gyro.present = true;
    return c;
  }
  SensorSample feed_gyro(const Eigen::Vector3d& rate_dps, int wobble = 0) {
    SetResetMeasurement m = measurement({0.2, 0.01 * (frame % 7), 0.4}, {0.001 * (frame % 5), 0, -1});
    for (std::size_t a = 0; a < 3; ++a) {
      m.set_frame.gyro_counts[a] = m.reset_frame.gyro_counts[a] =
          static_cast<std::int32_t>(std::lround(rate_dps[static_cast<int>(a)] * counts_per_dps)) + wobble * (frame % 3);
    }
    raw.push(m);
    gyro_acq.run({static_cast<std::uint64_t>(frame), frame * 10 * kNsPerMs, 0.01});
    ++frame;
    SensorSample s;
    EXPECT_TRUE(out.pop(s));
    return s;
  }
};
}  // namespace

TEST(SensorAcquisition, GyroCountsBecomeBodyRatesInDegreesPerSecond) {
  GyroRig r;
  const SensorSample s = r.feed_gyro({3.0, -1.5, 100.0}, 0);
  EXPECT_TRUE(s.gyro_present);
  EXPECT_NEAR(s.gyro_dps.x(), 3.0, 0.01);
  EXPECT_NEAR(s.gyro_dps.y(), -1.5, 0.01);
  EXPECT_NEAR(s.gyro_dps.z(), 100.0, 0.01);
  EXPECT_EQ(s.flags & flag::kGyroFaults, 0u);
}

TEST(SensorAcquisition, WithoutAGyroFittedNoRateIsReported) {
  Rig r;
  const SensorSample s = r.feed(r.measurement({0.2, 0, 0.4}));
  EXPECT_FALSE(s.gyro_present);
  EXPECT_EQ(s.flags & flag::kGyroFaults, 0u);
}

TEST(SensorAcquisition, GyroAtTheRailIsSaturatedAndBeyondMaxDpsIsOutOfRange) {
  GyroRig r;
  EXPECT_TRUE(r.feed_gyro({0, 0, 250.0}, 1).flags & flag::kGyroSaturated);
  const SensorSample fast = r.feed_gyro({0, 247.0, 0}, 1);
  EXPECT_TRUE(fast.flags & flag::kGyroOutOfRange);
  EXPECT_FALSE(fast.flags & flag::kGyroSaturated);
  EXPECT_EQ(r.feed_gyro({0, 200.0, 0}, 1).flags & flag::kGyroFaults, 0u);
}

TEST(SensorAcquisition, GyroRepeatingOnEveryAxisIsStuckAfterTheLimit) {
  GyroRig r;
  SensorSample s;
  for (int i = 0; i < r.config.gyro.stuck_count - 1; ++i) {
    s = r.feed_gyro({1.0, 2.0, 3.0}, 0);
    ASSERT_FALSE(s.flags & flag::kGyroStuck) << i;
  }
  EXPECT_TRUE(r.feed_gyro({1.0, 2.0, 3.0}, 0).flags & flag::kGyroStuck);
  EXPECT_FALSE(r.feed_gyro({1.0, 2.0, 3.0}, 1).flags & flag::kGyroStuck);  // moving again
}

TEST(SensorAcquisition, RecordedGyroNanIsNotFiniteAndAbsentGyroColumnsMeanNoGyro) {
  PhysicalRig r;
  r.port.next.gyro_present = true;
  SensorSample in{};
  in.mag_G = {0.2, 0, 0.4};
  in.acc_g = {0, 0, -1};
  in.gyro_present = true;
  in.gyro_dps = {0.0, NAN, 0.0};
  r.port.next = in;
  r.port.have = true;
  r.acq.run({0, 0, 0.01});
  SensorSample s;
  ASSERT_TRUE(r.out.pop(s));
  EXPECT_TRUE(s.flags & flag::kGyroNotFinite);
  EXPECT_FALSE(s.flags & flag::kGyroOutOfRange);
  EXPECT_FALSE(r.feed({0.2, 0, 0.4}).flags & flag::kGyroFaults);  // no gyro columns: no gyro
}

TEST(SensorAcquisition, ItsRangeChecksOnTheSquaredLengthGiveTheAnswerOfTheSquareRoot) {
  // Every double within 200 ulps of each limit's square, and of the squares of its neighbours,
  // plus 0, NaN and infinity: above/below agree with comparing sqrt, the check they replace.
  for (const double limit : {0.0, 1e-3, 0.1, 0.3, 1.0, 1.1, 2.0, 3.0, 8.0, 16.0, 100.0, 1e150}) {
    const NormLimit check(limit);
    std::vector<double> xs = {0.0, std::nan(""), std::numeric_limits<double>::infinity(), 1e-300, 1e300};
    for (const double l : {std::nextafter(limit, 0.0), limit, std::nextafter(limit, 1e308)}) {
      double x = l * l;
      for (int i = 0; i < 200; ++i) x = std::nextafter(x, 0.0);
      for (int i = 0; i < 400; ++i, x = std::nextafter(x, 1e308)) xs.push_back(x);
    }
    for (const double x : xs) {
      EXPECT_EQ(check.above(x), std::sqrt(x) > limit) << "limit " << limit << ", x " << x;
      EXPECT_EQ(check.below(x), std::sqrt(x) < limit) << "limit " << limit << ", x " << x;
    }
  }
}

