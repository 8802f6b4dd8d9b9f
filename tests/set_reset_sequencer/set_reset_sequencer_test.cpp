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
    if (p == StrapPulse::kSet && fail_set_after >= 0 && set_pulses++ >= fail_set_after) return false;
    return strap_ok && (p == StrapPulse::kSet || reset_ok);
  }
  bool read_adc(AdcFrame& out) override {
    log.push_back("ADC@" + std::to_string(clock_.now_ns()));
    for (int a = 0; a < 3; ++a) out.mag_counts[static_cast<std::size_t>(a)] = offset[a] + strap * field[a];
    return adc_ok;
  }
  ClockPort& clock_;
  std::vector<std::string> log;
  int strap = 1;
  bool strap_ok = true, adc_ok = true, reset_ok = true;
  int fail_set_after = -1;  // >= 0: SET pulses after this many fail
  int set_pulses = 0;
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

// One frame the way the executive runs it: run(), then sleep until each wake-up and run() again.
// Returns the number of wake-ups.
int run_frame(SetResetSequencer& seq, SimClock& clock, std::uint64_t index) {
  const FrameContext frame{index, clock.now_ns(), 0.01};
  seq.run(frame);
  int wake_ups = 0;
  for (; seq.wake_up_ns() != kNoWakeUp; ++wake_ups) {
    clock.sleep_until_ns(seq.wake_up_ns());
    seq.run(frame);
  }
  return wake_ups;
}

TEST(SetResetSequencer, FirstCyclePulsesSetAndReturnsWithAWakeUpInsteadOfWaiting) {
  NodeConfig config;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  seq.run({0, 0, 0.01});
  EXPECT_EQ(port.log, (std::vector<std::string>{"SET@0"}));
  EXPECT_EQ(seq.state(), SetResetSequencer::State::kSetSettle);
  EXPECT_EQ(seq.wake_up_ns(), 50000);  // the 50 us set settle time
  EXPECT_EQ(clock.now_ns(), 0);        // it did not wait: the clock only moves when slept on
  EXPECT_TRUE(out.empty());
}

TEST(SetResetSequencer, EachWakeUpAdvancesTheStatesUntilTheMeasurementIsOut) {
  NodeConfig config;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  seq.run({0, 0, 0.01});
  clock.sleep_until_ns(seq.wake_up_ns());
  seq.run({0, 0, 0.01});
  EXPECT_EQ(seq.state(), SetResetSequencer::State::kResetSettle);
  EXPECT_EQ(seq.wake_up_ns(), 100000);
  EXPECT_TRUE(out.empty());
  clock.sleep_until_ns(seq.wake_up_ns());
  seq.run({0, 0, 0.01});
  EXPECT_EQ(seq.state(), SetResetSequencer::State::kIdle);
  EXPECT_EQ(seq.wake_up_ns(), kNoWakeUp);
  // The strap is left SET for the next cycle.
  EXPECT_EQ(port.log, (std::vector<std::string>{"SET@0", "ADC@50000", "RESET@50000", "ADC@100000", "SET@100000"}));
  SetResetMeasurement m;
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.full_cycle);
  // eq. 7: (Vset - Vreset)/2 = S*H, (Vset + Vreset)/2 = Vos
  EXPECT_EQ(m.field_counts, Eigen::Vector3d(300, -200, 100));
  EXPECT_EQ(m.offset_counts, Eigen::Vector3d(-50, 40, 7));
  EXPECT_EQ(m.flags, 0u);
  EXPECT_EQ(m.time_ns, 75000);  // halfway between the two conversions
}

TEST(SetResetSequencer, ResumedBeforeItsWakeUpTimeItAsksForTheSameWakeUpAgain) {
  NodeConfig config;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  seq.run({0, 0, 0.01});
  clock.set_ns(49999);
  seq.run({0, 0, 0.01});
  EXPECT_EQ(seq.state(), SetResetSequencer::State::kSetSettle);
  EXPECT_EQ(seq.wake_up_ns(), 50000);
  EXPECT_EQ(port.log.size(), 1u);
}

TEST(SetResetSequencer, AfterTheFirstCycleTheStrapIsAlreadySetSoACycleHasOneWakeUpAfterTheResetPulse) {
  NodeConfig config;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  run_frame(seq, clock, 0);
  SetResetMeasurement m;
  out.pop(m);
  port.log.clear();
  clock.set_ns(10 * kNsPerMs);
  seq.run({1, clock.now_ns(), 0.01});
  EXPECT_EQ(port.log, (std::vector<std::string>{"ADC@10000000", "RESET@10000000"}));
  EXPECT_EQ(seq.wake_up_ns(), 10 * kNsPerMs + 50000);
  clock.sleep_until_ns(seq.wake_up_ns());
  seq.run({1, clock.now_ns(), 0.01});
  EXPECT_EQ(seq.wake_up_ns(), kNoWakeUp);
  EXPECT_EQ(port.log.back(), "SET@10050000");
  ASSERT_TRUE(out.pop(m));
  EXPECT_EQ(m.field_counts, Eigen::Vector3d(300, -200, 100));
  EXPECT_EQ(m.time_ns, 10 * kNsPerMs + 25000);  // halfway between the two conversions, 50 us apart
}

TEST(SetResetSequencer, SettleTimesComeFromConfig) {
  NodeConfig config;
  config.set_reset.set_settle_us = 120;
  config.set_reset.reset_settle_us = 30;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  run_frame(seq, clock, 0);
  EXPECT_EQ(port.log[1], "ADC@120000");
  EXPECT_EQ(port.log[3], "ADC@150000");
}

TEST(SetResetSequencer, ASetPulseNotYetSettledAtTheNextCycleIsWaitedFor) {
  NodeConfig config;
  config.set_reset.set_settle_us = 120;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  run_frame(seq, clock, 0);  // ends with the SET pulse at 170 us
  clock.set_ns(200000);      // a frame only 30 us later
  seq.run({1, clock.now_ns(), 0.01});
  EXPECT_EQ(seq.state(), SetResetSequencer::State::kSetSettle);
  EXPECT_EQ(seq.wake_up_ns(), 170000 + 120000);
}

TEST(SetResetSequencer, EveryNthFrameIsAFullCycleAndTheFramesBetweenReadOnceWithoutPulseOrWakeUp) {
  NodeConfig config;
  config.set_reset.cycle_every_frames = 5;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  std::string kinds;
  for (int i = 0; i < 12; ++i) {
    clock.set_ns(i * 10 * kNsPerMs);
    port.log.clear();
    const int wake_ups = run_frame(seq, clock, static_cast<std::uint64_t>(i));
    SetResetMeasurement m;
    ASSERT_TRUE(out.pop(m));
    kinds += m.full_cycle ? 'F' : 's';
    if (!m.full_cycle) {
      EXPECT_EQ(port.log.size(), 1u) << "frame " << i << ": one conversion, no pulse";
      EXPECT_EQ(wake_ups, 0);
      EXPECT_EQ(m.time_ns, clock.now_ns());
    } else {
      EXPECT_EQ(wake_ups, i == 0 ? 2 : 1);
    }
    // Vset - Vos: the strap is SET between cycles.
    EXPECT_NEAR((m.field_counts - Eigen::Vector3d(300, -200, 100)).norm(), 0.0, 1e-9) << "frame " << i;
  }
  EXPECT_EQ(kinds, "FssssFssssFs");
  EXPECT_EQ(seq.counters().cycle_count, 3u);
}

TEST(SetResetSequencer, BetweenCyclesTheLastCyclesOffsetIsUsedAndTheNextCycleRefreshesIt) {
  NodeConfig config;
  config.set_reset.cycle_every_frames = 4;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  SetResetMeasurement m;
  run_frame(seq, clock, 0);
  ASSERT_TRUE(out.pop(m));
  port.offset[0] = -50 + 8;  // the offset moves after the cycle by 8 counts
  std::vector<double> offset_used, field_x;
  for (int i = 1; i < 6; ++i) {
    clock.set_ns(i * 10 * kNsPerMs);
    run_frame(seq, clock, static_cast<std::uint64_t>(i));
    ASSERT_TRUE(out.pop(m));
    offset_used.push_back(m.offset_counts.x());
    field_x.push_back(m.field_counts.x());
  }
  // Frames 1-3 reuse the old offset (their field is off by the step); frame 4 cycles and
  // measures the new one; frame 5 uses it.
  EXPECT_EQ(offset_used, (std::vector<double>{-50, -50, -50, -42, -42}));
  EXPECT_EQ(field_x, (std::vector<double>{308, 308, 308, 300, 300}));
}

TEST(SetResetSequencer, TheCycleScheduleCountsFramesSoAClockJumpNeitherHastensNorDelaysIt) {
  NodeConfig config;
  config.set_reset.cycle_every_frames = 3;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  std::string kinds;
  const TimeNs times_ns[] = {50 * kNsPerSecond, 10 * kNsPerSecond, 900 * kNsPerSecond, 900 * kNsPerSecond + 1,
                             901 * kNsPerSecond, 2 * kNsPerSecond};
  std::uint64_t i = 0;
  for (TimeNs t : times_ns) {
    clock.set_ns(t);
    run_frame(seq, clock, i++);
    SetResetMeasurement m;
    ASSERT_TRUE(out.pop(m));
    kinds += m.full_cycle ? 'F' : 's';
    EXPECT_NEAR((m.field_counts - Eigen::Vector3d(300, -200, 100)).norm(), 0.0, 1e-9);
  }
  EXPECT_EQ(kinds, "FssFss");
}

TEST(SetResetSequencer, AfterTheClockWentBehindTheLastSetPulseTheStrapIsPulsedAgain) {
  NodeConfig config;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  clock.set_ns(50 * kNsPerSecond);
  run_frame(seq, clock, 0);
  port.log.clear();
  clock.set_ns(10 * kNsPerSecond);  // 40 s back: the settle since the last pulse cannot be judged
  run_frame(seq, clock, 1);
  ASSERT_FALSE(port.log.empty());
  EXPECT_EQ(port.log[0], "SET@10000000000");
  EXPECT_EQ(port.log[1], "ADC@10000050000");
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
    run_through_wake_ups(seq, f, clock);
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
      run_through_wake_ups(seq, {0, clock.now_ns(), 0.01}, clock);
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
  run_through_wake_ups(seq, {0, 0, 0.01}, clock);
  out.pop(m);
  port.offset[0] = -50 + 100;  // step of 100 counts
  for (int i = 1; i <= 100; ++i) {  // one second of cycles
    clock.set_ns(i * 10 * kNsPerMs);
    run_through_wake_ups(seq, {0, clock.now_ns(), 0.01}, clock);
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
  run_through_wake_ups(seq, {0, 0, 0.01}, clock);
  EXPECT_EQ(seq.state(), SetResetSequencer::State::kIdle);
  EXPECT_EQ(seq.counters().strap_fault_count, 1u);
  SetResetMeasurement m;
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.flags & flag::kStrapFault);
  // Recovery: the next clean full cycle clears the fault.
  port.strap_ok = true;
  clock.set_ns(10 * kNsPerMs);
  run_through_wake_ups(seq, {1, clock.now_ns(), 0.01}, clock);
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
  run_through_wake_ups(seq, {0, 0, 0.01}, clock);
  SetResetMeasurement m;
  out.pop(m);
  port.adc_ok = false;
  clock.set_ns(10 * kNsPerMs);
  run_through_wake_ups(seq, {1, clock.now_ns(), 0.01}, clock);
  EXPECT_EQ(seq.state(), SetResetSequencer::State::kIdle);
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.flags & flag::kAdcFault);
  EXPECT_EQ(seq.counters().adc_fault_count, 1u);
}

TEST(SetResetSequencer, AResetPulseFailingAtTheWakeUpIsFlaggedInThatFrameAndTheNextFrameCycles) {
  NodeConfig config;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  run_frame(seq, clock, 0);
  SetResetMeasurement m;
  out.pop(m);
  port.reset_ok = false;
  clock.set_ns(10 * kNsPerMs);
  EXPECT_EQ(run_frame(seq, clock, 1), 0);  // no wake-up after a failed pulse
  EXPECT_EQ(seq.state(), SetResetSequencer::State::kIdle);
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.flags & flag::kStrapFault);
  EXPECT_EQ(seq.counters().strap_fault_count, 1u);
  // The strap's orientation is unknown now: the next cycle starts with a SET pulse.
  port.reset_ok = true;
  port.log.clear();
  clock.set_ns(20 * kNsPerMs);
  run_frame(seq, clock, 2);
  ASSERT_TRUE(out.pop(m));
  EXPECT_EQ(port.log.front(), "SET@20000000");
  EXPECT_FALSE(m.flags & flag::kStrapFault);
}

TEST(SetResetSequencer, TheSetPulseForTheNextCycleFailingFlagsThisMeasurementAndTheNextFrameCyclesAgain) {
  NodeConfig config;
  config.set_reset.cycle_every_frames = 10;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  port.fail_set_after = 1;  // the first SET pulse works, the one that ends the cycle does not
  run_frame(seq, clock, 0);
  SetResetMeasurement m;
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.full_cycle);
  EXPECT_TRUE(m.flags & flag::kStrapFault);
  port.fail_set_after = -1;
  clock.set_ns(10 * kNsPerMs);
  run_frame(seq, clock, 1);  // not a set-only reading: the strap is not known SET
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.full_cycle);
  EXPECT_FALSE(m.flags & flag::kStrapFault);
}

TEST(SetResetSequencer, AConversionFailingBetweenCyclesIsFlaggedAndTheNextFrameCycles) {
  NodeConfig config;
  config.set_reset.cycle_every_frames = 10;
  SimClock clock;
  RecordingPort port(clock);
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  run_frame(seq, clock, 0);
  SetResetMeasurement m;
  out.pop(m);
  port.adc_ok = false;
  clock.set_ns(10 * kNsPerMs);
  run_frame(seq, clock, 1);
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.flags & flag::kAdcFault);
  port.adc_ok = true;
  clock.set_ns(20 * kNsPerMs);
  run_frame(seq, clock, 2);
  ASSERT_TRUE(out.pop(m));
  EXPECT_TRUE(m.full_cycle);
  EXPECT_FALSE(m.flags & flag::kAdcFault);
}

// Set/reset every 10th frame on the temperature test's ramp (the note's worst offset tempco):
// between cycles the field error is the offset's drift since the last cycle, at most 9 frames of
// it, not the low-pass's lag (5 s of drift, 50x more).
TEST(SetResetSequencer, EveryTenthFrameTheFieldErrorIsOnlyTheOffsetDriftSinceTheLastCycle) {
  NodeConfig config = quiet_config();
  config.sim.bridge_offset_mV = -3.0;
  config.sim.bridge_offset_tempco_mV_per_C = 0.01;
  config.sim.temp_start_C = -40.0;
  config.sim.temp_rate_C_per_s = 1.25;
  config.set_reset.offset_drift_limit_mG = 10000;
  config.sim.sensitivity_tempco_per_C = 0.0;
  config.mag.sensitivity_tempco_per_C = 0.0;
  config.set_reset.cycle_every_frames = 10;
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
  double worst_error_G = 0.0;
  for (int i = 0; i < 10000; ++i) {
    clock.set_ns(i * 10 * kNsPerMs);
    const FrameContext f{static_cast<std::uint64_t>(i), clock.now_ns(), 0.01};
    run_through_wake_ups(seq, f, clock);
    acq.run(f);
    SensorSample s;
    ASSERT_TRUE(samples.pop(s));
    worst_error_G = std::max(worst_error_G, (s.mag_G - truth).cwiseAbs().maxCoeff());
  }
  // 0.01 mV/degC x 1.25 degC/s at 5 mV/G: 2.5 mG/s of fake field on the fastest axis; the last
  // reading before a cycle is 90 ms after the one before it.
  const double drift_G_per_s = 0.01 * 1.25 / 5.0;
  EXPECT_LT(worst_error_G, drift_G_per_s * 0.09 * 1.1);
  EXPECT_GT(worst_error_G, drift_G_per_s * 0.09 * 0.5);
}
