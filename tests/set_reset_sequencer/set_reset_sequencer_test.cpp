#include "components/set_reset_sequencer/set_reset_sequencer.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "components/sensor_acquisition/sensor_acquisition.hpp"
#include "interfaces/frames.hpp"
#include "platform/sim/sim_clock.hpp"
#include "platform/sim/sim_sensor_port.hpp"

using namespace strapdown;

namespace {

// Records what the sequencer asks of the hardware, and when.
class RecordingPort final : public SensorPort {
 public:
  explicit RecordingPort(ClockPort& clock) : clock_(clock) {}
  bool pulse_strap(StrapPulse p) override {
    log.push_back((p == StrapPulse::kSet ? "SET@" : "RESET@") + std::to_string(clock_.now_ns()));
    strap = p == StrapPulse::kSet ? 1 : -1;
    return strap_ok;
  }
  bool read_adc(AdcFrame& out) override {
    log.push_back("ADC@" + std::to_string(clock_.now_ns()));
    for (int a = 0; a < 3; ++a) out.mag_counts[static_cast<std::size_t>(a)] = offset[a] + strap * field[a];
    return adc_ok;
  }
  ClockPort& clock_;
  std::vector<std::string> log;
  int strap = 1;
  bool strap_ok = true, adc_ok = true;
  int field[3] = {300, -200, 100};
  int offset[3] = {-50, 40, 7};
};

NodeConfig quiet_config() {
  NodeConfig c;
  c.sim.mag_noise_G = c.sim.mag_linearity_fs = c.sim.mag_hysteresis_fs = c.sim.mag_repeatability_fs = 0.0;
  c.sim.sensitivity_mismatch_per_C = 0.0;
  c.sim.acc_noise_g = 0.0;
  c.mag.adc_bits = 20;
  c.mag.adc_ref_V = 1.5;  // room for the note's -3 mV bridge offset (x128 = -0.38 V)
  c.acc.adc_bits = 20;
  c.mag.stuck_count = 0;
  c.acc.stuck_count = 0;
  return c;
}

}  // namespace

TEST(SetResetSequencer, RunsSetSettleSampleResetSettleSampleInOrder) {
  NodeConfig config;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  seq.run({0, 0, 0.01});
  ASSERT_EQ(port.log.size(), 4u);
  EXPECT_EQ(port.log[0], "SET@0");
  EXPECT_EQ(port.log[1], "ADC@50000");     // after the 50 us set settle time
  EXPECT_EQ(port.log[2], "RESET@50000");
  EXPECT_EQ(port.log[3], "ADC@100000");    // after the 50 us reset settle time
  EXPECT_EQ(seq.state(), SetResetSequencer::State::kIdle);
  SetResetMeasurement m;
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.full_cycle);
  // eq. 7: (Vset - Vreset)/2 = S*H, (Vset + Vreset)/2 = Vos
  EXPECT_EQ(m.field_counts, Eigen::Vector3d(300, -200, 100));
  EXPECT_EQ(m.offset_counts, Eigen::Vector3d(-50, 40, 7));
  EXPECT_EQ(m.flags, 0u);
}

TEST(SetResetSequencer, SettleTimesComeFromConfig) {
  NodeConfig config;
  config.set_reset.set_settle_us = 120;
  config.set_reset.reset_settle_us = 30;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  seq.run({0, 0, 0.01});
  EXPECT_EQ(port.log[1], "ADC@120000");
  EXPECT_EQ(port.log[3], "ADC@150000");
}

TEST(SetResetSequencer, BetweenCyclesReadsOnceAndCorrectsWithTheTrackedOffset) {
  NodeConfig config;
  config.set_reset.cycle_period_ms = 50;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  int full = 0, single = 0;
  for (int i = 0; i < 10; ++i) {
    clock.set_ns(i * 10 * kNsPerMs);
    seq.run({static_cast<std::uint64_t>(i), clock.now_ns(), 0.01});
    SetResetMeasurement m;
    ASSERT_TRUE(out.pop(m));
    (m.full_cycle ? full : single)++;
    EXPECT_NEAR((m.field_counts - Eigen::Vector3d(300, -200, 100)).norm(), 0.0, 1e-9);
  }
  EXPECT_EQ(full, 2);
  EXPECT_EQ(single, 8);
}

TEST(SetResetSequencer, SensorAndAmplifierOffsetsCancelAcrossTheTemperatureRange) {
  NodeConfig config = quiet_config();
  config.sim.bridge_offset_mV = -3.0;  // the note's Figure 6 part
  config.sim.bridge_offset_tempco_mV_per_C = 0.01;
  config.sim.amp_offset_mV = 0.5;
  config.sim.temp_start_C = -40.0;
  config.sim.temp_rate_C_per_s = 1.25;  // -40 .. +85 degC over 100 s
  config.set_reset.offset_drift_limit_mG = 10000;
  // Offsets only: the sensitivity tempco is acquisition's business, tested there.
  config.sim.sensitivity_tempco_per_C = 0.0;
  config.mag.sensitivity_tempco_per_C = 0.0;
  sim::ProfileOptions p;
  p.kind = sim::ProfileKind::kStatic;
  p.heading_deg = 30.0;
  sim::Trajectory trajectory(p);
  SimClock clock;
  sim::SimSensorPort sensor(config, trajectory, clock);
  MeasurementQueue measurements;
  SampleQueue samples;
  SetResetSequencer seq(config.set_reset, config.mag, sensor, clock, measurements);
  SensorAcquisition acq(config.mag, config.acc, config.temp, config.attitude, &measurements, nullptr, samples);
  const Eigen::Vector3d truth = sensor.installed_field_G(trajectory.at(0));
  double worst_error_G = 0.0, smallest_offset_G = 1e9;
  for (int i = 0; i < 10000; ++i) {
    clock.set_ns(i * 10 * kNsPerMs);
    const FrameContext f{static_cast<std::uint64_t>(i), clock.now_ns(), 0.01};
    seq.run(f);
    SetResetMeasurement peek;
    acq.run(f);
    SensorSample s;
    ASSERT_TRUE(samples.pop(s));
    worst_error_G = std::max(worst_error_G, (s.mag_G - truth).cwiseAbs().maxCoeff());
    smallest_offset_G = std::min(smallest_offset_G, seq.tracked_offset_mG().cwiseAbs().minCoeff() * 1e-3);
  }
  // The offset is hundreds of mG of fake field, and moves with temperature, yet the field is exact
  // to within the 20-bit ADC's resolution.
  EXPECT_GT(smallest_offset_G, 0.1);
  EXPECT_LT(worst_error_G, 5e-6);
}

TEST(SetResetSequencer, OffsetDriftBeyondTheLimitRaisesTheFlag) {
  NodeConfig config = quiet_config();
  config.set_reset.offset_drift_limit_mG = 30.0;
  config.set_reset.offset_filter_tau_s = 1.0;
  sim::ProfileOptions p;
  sim::Trajectory trajectory(p);
  SimClock clock;
  sim::SimSensorPort sensor(config, trajectory, clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, sensor, clock, out);
  auto run_until = [&](double t_s) {
    SetResetMeasurement m;
    for (; clock.now_ns() < from_seconds(t_s); clock.advance_ns(10 * kNsPerMs)) {
      seq.run({0, clock.now_ns(), 0.01});
      out.pop(m);
    }
    return m;
  };
  EXPECT_FALSE(run_until(5.0).flags & flag::kOffsetDrift);
  sensor.faults().offset_drift_mV_per_s = 0.05;  // 10 mG/s of fake field at 5 mV/G
  const SetResetMeasurement early = run_until(6.0);
  EXPECT_FALSE(early.flags & flag::kOffsetDrift);
  const SetResetMeasurement late = run_until(20.0);
  EXPECT_TRUE(late.flags & flag::kOffsetDrift);
  EXPECT_GT(seq.tracked_offset_mG().cwiseAbs().maxCoeff(), 30.0);
}

TEST(SetResetSequencer, TrackedOffsetFollowsAStepWithTheConfiguredTimeConstant) {
  NodeConfig config;
  config.set_reset.offset_filter_tau_s = 1.0;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  SetResetMeasurement m;
  seq.run({0, 0, 0.01});
  out.pop(m);
  port.offset[0] = -50 + 100;  // step of 100 counts
  for (int i = 1; i <= 100; ++i) {  // one second of cycles
    clock.set_ns(i * 10 * kNsPerMs);
    seq.run({0, clock.now_ns(), 0.01});
    out.pop(m);
  }
  const double moved = m.tracked_offset_counts.x() - (-50.0);
  EXPECT_NEAR(moved / 100.0, 1.0 - std::exp(-1.0), 0.02);
}

TEST(SetResetSequencer, StrapFailureReturnsToTheFirstStateAndFlagsAtOnce) {
  NodeConfig config;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  port.strap_ok = false;
  seq.run({0, 0, 0.01});
  EXPECT_EQ(seq.state(), SetResetSequencer::State::kIdle);
  EXPECT_EQ(seq.counters().strap_fault_count, 1u);
  SetResetMeasurement m;
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.flags & flag::kStrapFault);
  // Recovery: the next clean full cycle clears the fault.
  port.strap_ok = true;
  clock.set_ns(10 * kNsPerMs);
  seq.run({1, clock.now_ns(), 0.01});
  ASSERT_TRUE(out.pop(m));
  EXPECT_FALSE(m.flags & flag::kStrapFault);
  EXPECT_TRUE(m.full_cycle);
}

TEST(SetResetSequencer, AdcFailureReturnsToTheFirstStateAndFlags) {
  NodeConfig config;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  seq.run({0, 0, 0.01});
  SetResetMeasurement m;
  out.pop(m);
  port.adc_ok = false;
  clock.set_ns(10 * kNsPerMs);
  seq.run({1, clock.now_ns(), 0.01});
  EXPECT_EQ(seq.state(), SetResetSequencer::State::kIdle);
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.flags & flag::kAdcFault);
  EXPECT_EQ(seq.counters().adc_fault_count, 1u);
}

TEST(SetResetSequencer, ClockGoingBackwardStartsAFullCycleAtOnce) {
  NodeConfig config;
  config.set_reset.cycle_period_ms = 100;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  clock.set_ns(50 * kNsPerSecond);
  seq.run({0, clock.now_ns(), 0.01});
  SetResetMeasurement m;
  out.pop(m);
  clock.set_ns(10 * kNsPerSecond);  // 40 s back
  seq.run({1, clock.now_ns(), 0.01});
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.full_cycle);
}
