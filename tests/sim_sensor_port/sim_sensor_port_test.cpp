// The simulated sensor head's rate gyro and engine vibration (issue 10).
#include "platform/sim/sim_sensor_port.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "libraries/node_config/node_config.hpp"
#include "interfaces/frames.hpp"
#include "platform/sim/sim_clock.hpp"

using namespace strapdown;
using namespace strapdown::sim;

namespace {
struct Head {
  NodeConfig config;
  SimClock clock;
  std::optional<Trajectory> trajectory;
  std::optional<SimSensorPort> port;
  explicit Head(const ProfileOptions& p, void (*tweak)(NodeConfig&) = nullptr) {
    config.gyro.present = true;
    if (tweak) tweak(config);
    trajectory.emplace(p);
    port.emplace(config, *trajectory, clock);
  }
  AdcFrame read(double t_s) {
    clock.set_ns(from_seconds(t_s));
    AdcFrame f;
    EXPECT_TRUE(port->read_adc(f));
    return f;
  }
  double dps(std::int32_t counts) const { return counts * gyro_dps_per_count(config.gyro); }
  double g(std::int32_t counts) const { return counts * acc_g_per_count(config.acc); }
};

// Amplitude of the line at f_Hz in x sampled at rate_Hz (a single-bin DFT).
double line_amplitude(const std::vector<double>& x, double rate_Hz, double f_Hz) {
  std::complex<double> sum = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sum += x[i] * std::polar(1.0, -2.0 * std::numbers::pi * f_Hz * static_cast<double>(i) / rate_Hz);
  }
  return 2.0 * std::abs(sum) / static_cast<double>(x.size());
}
}  // namespace

TEST(SimSensorPort, GyroReadsTheBodyRateWithItsTurnOnBias) {
  ProfileOptions p;
  p.kind = ProfileKind::kSwing;
  p.swing_rate_deg_s = 10.0;
  Head h(p, [](NodeConfig& c) {
    c.sim.gyro_noise_dps_rt_Hz = 0.0;
    c.sim.gyro_scale_error = 0.0;
    c.sim.gyro_misalignment_deg = 0.0;
  });
  const AdcFrame f = h.read(3.0);
  EXPECT_NEAR(h.dps(f.gyro_counts[0]), 0.2, 0.01);
  EXPECT_NEAR(h.dps(f.gyro_counts[1]), -0.15, 0.01);
  EXPECT_NEAR(h.dps(f.gyro_counts[2]), 10.0 + 0.1, 0.01);
}

TEST(SimSensorPort, GyroBiasDriftsWithTemperatureAndScaleErrorScalesTheRate) {
  ProfileOptions p;
  p.kind = ProfileKind::kSwing;
  p.swing_rate_deg_s = 100.0;
  Head h(p, [](NodeConfig& c) {
    c.sim.gyro_noise_dps_rt_Hz = 0.0;
    c.sim.gyro_misalignment_deg = 0.0;
    c.sim.gyro_bias_dps = {0, 0, 0};
    c.sim.temp_rate_C_per_s = 1.0;  // 20 degC at t = 0, 50 degC at 30 s
  });
  const AdcFrame f = h.read(30.0);
  EXPECT_NEAR(h.dps(f.gyro_counts[0]), 0.005 * 30.0, 0.01);
  EXPECT_NEAR(h.dps(f.gyro_counts[2]), 100.0 * (1.0 + 0.003) + 0.005 * 30.0, 0.01);
}

TEST(SimSensorPort, GyroNoiseHasTheConfiguredDensity) {
  ProfileOptions p;
  Head h(p);
  std::vector<double> x;
  for (int i = 0; i < 20000; ++i) x.push_back(h.dps(h.read(i * 0.01).gyro_counts[0]));
  double mean = 0, sq = 0;
  for (double v : x) mean += v / static_cast<double>(x.size());
  for (double v : x) sq += (v - mean) * (v - mean) / static_cast<double>(x.size());
  EXPECT_NEAR(std::sqrt(sq), 0.01 * std::sqrt(100.0 / 2.0), 0.01);  // density * sqrt(rate / 2)
}

TEST(SimSensorPort, EngineVibrationPutsLinesAt40And80HzAndAt100HzThe80HzLineAliasesTo20Hz) {
  ProfileOptions p;
  auto shake = [](NodeConfig& c) {
    c.sim.vibration_g = 0.3;
    c.sim.acc_noise_g = 0.0;
  };
  {
    Head h(p, shake);
    std::vector<double> z;
    for (int i = 0; i < 1000; ++i) z.push_back(h.g(h.read(i * 0.001).acc_counts[2]) + 1.0);
    // Body z carries the peak: 0.6 of it on the shaft line, 0.4 on the blade pass.
    EXPECT_NEAR(line_amplitude(z, 1000.0, 40.0), 0.6 * 0.3, 0.005);
    EXPECT_NEAR(line_amplitude(z, 1000.0, 80.0), 0.4 * 0.3, 0.005);
    EXPECT_LT(line_amplitude(z, 1000.0, 20.0), 0.01);
  }
  {
    Head h(p, shake);
    std::vector<double> x;
    for (int i = 0; i < 1000; ++i) x.push_back(h.g(h.read(i * 0.001).acc_counts[0]));
    EXPECT_NEAR(line_amplitude(x, 1000.0, 40.0), 0.5 * 0.6 * 0.3, 0.005);  // half on x
  }
  {
    Head h(p, shake);
    std::vector<double> z;
    for (int i = 0; i < 1000; ++i) z.push_back(h.g(h.read(i * 0.01).acc_counts[2]) + 1.0);
    EXPECT_NEAR(line_amplitude(z, 100.0, 20.0), 0.4 * 0.3, 0.005);  // 80 Hz folded about 50 Hz
    EXPECT_NEAR(line_amplitude(z, 100.0, 40.0), 0.6 * 0.3, 0.005);
  }
}
