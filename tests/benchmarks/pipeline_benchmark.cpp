// Cost per sample of each pipeline stage and of the whole frame (Google Benchmark).
// Figures are recorded in docs/performance.md with the machine and the command.
#include <benchmark/benchmark.h>

#include <cmath>

#include "components/accel_monitor/accel_monitor.hpp"
#include "components/attitude_heading/attitude_heading.hpp"
#include "topology/node_topology/node_topology.hpp"
#include "components/sensor_acquisition/sensor_acquisition.hpp"
#include "components/set_reset_sequencer/set_reset_sequencer.hpp"
#include "interfaces/frames.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/sim/sim_clock.hpp"

using namespace strapdown;

namespace {

// A sensor port that costs nothing, so the sequencer's own work is what is measured.
class CheapPort final : public SensorPort {
 public:
  bool pulse_strap(StrapPulse p) override {
    sign_ = p == StrapPulse::kSet ? 1 : -1;
    return true;
  }
  bool read_adc(AdcFrame& out) override {
    ++n_;
    out.mag_counts = {sign_ * 400 + (n_ & 3), sign_ * -300 + 20, sign_ * 900 - 10};
    out.acc_counts = {120 + (n_ & 1), -40, -16384};
    out.temp_counts = 320;
    return true;
  }

 private:
  int sign_ = 1;
  int n_ = 0;
};

SensorSample moving_sample(std::int64_t i) {
  const double h = deg_to_rad(static_cast<double>(i % 3600) * 0.1);
  const Eigen::Matrix3d c = body_from_ned(h, deg_to_rad(5.0), deg_to_rad(-3.0));
  SensorSample s;
  s.time_ns = i * 10 * kNsPerMs;
  s.mag_G = c * field_ned(0.5, 60.0, 0.0);
  s.acc_g = c * Eigen::Vector3d(0, 0, -1);
  return s;
}

void BM_SetResetSequencerFullCycle(benchmark::State& state) {
  NodeConfig config;
  config.set_reset.set_settle_us = config.set_reset.reset_settle_us = 0;  // no waiting in the figure
  SimClock clock;
  CheapPort port;
  MeasurementQueue out;
  SetResetSequencer seq(config.set_reset, config.mag, port, clock, out);
  SetResetMeasurement m;
  std::uint64_t i = 0;
  for (auto _ : state) {
    clock.set_ns(static_cast<TimeNs>(i) * 10 * kNsPerMs);
    run_through_wake_ups(seq, {i++, clock.now_ns(), 0.01}, clock);
    out.pop(m);
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_SetResetSequencerFullCycle);

void BM_SensorAcquisitionFromCounts(benchmark::State& state) {
  NodeConfig config;
  config.mag.stuck_count = config.acc.stuck_count = 0;
  MeasurementQueue in;
  SampleQueue out;
  SensorAcquisition acq(config.mag, config.acc, config.temp, config.attitude, &in, nullptr, out);
  SetResetMeasurement m;
  m.field_counts = {400, -300, 900};
  m.set_frame.acc_counts = m.reset_frame.acc_counts = {120, -40, -16384};
  m.set_frame.temp_counts = m.reset_frame.temp_counts = 320;
  SensorSample s;
  for (auto _ : state) {
    in.push(m);
    acq.run({0, 0, 0.01});
    out.pop(s);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_SensorAcquisitionFromCounts);

void BM_AttitudeHeadingSolve(benchmark::State& state) {
  NodeConfig config;
  IdentityCalibration identity;
  SampleQueue in;
  SolutionQueue out;
  AttitudeHeading attitude(config.attitude, identity, in, out);
  std::int64_t i = 0;
  for (auto _ : state) {
    AttitudeSolution s = attitude.solve(moving_sample(i++));
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_AttitudeHeadingSolve);

// The gates' estimators on their own: O(1) per sample whatever the window or the rate.
void BM_HeadingRateEstimatorUpdate(benchmark::State& state) {
  HeadingRateEstimator rate(0.8, 0.25);
  std::int64_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(rate.update(i * 10 * kNsPerMs, std::fmod(static_cast<double>(i) * 0.03, 360.0)));
    ++i;
  }
}
BENCHMARK(BM_HeadingRateEstimatorUpdate);

void BM_DipRateEstimatorUpdate(benchmark::State& state) {
  SlopeEstimator<1> slope(0.4, 0.25);
  std::int64_t i = 0;
  const Eigen::Matrix<double, 1, 1> change(1e-3);
  for (auto _ : state) {
    slope.update(i++ * 10 * kNsPerMs, change);
    benchmark::DoNotOptimize(slope.slope_per_s());
  }
}
BENCHMARK(BM_DipRateEstimatorUpdate);

void BM_VectorLowPassUpdate(benchmark::State& state) {
  VectorLowPass lp(0.1, 0.25);
  std::int64_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(lp.update(i * 10 * kNsPerMs, Eigen::Vector3d(0.01 * static_cast<double>(i & 7), 0, -1)));
    ++i;
  }
}
BENCHMARK(BM_VectorLowPassUpdate);

void BM_AccelMonitorAssess(benchmark::State& state) {
  NodeConfig config;
  SolutionQueue in, out;
  AccelMonitor monitor(config.monitor, in, out);
  AttitudeSolution s;
  std::int64_t i = 0;
  for (auto _ : state) {
    s.time_ns = i++ * 10 * kNsPerMs;
    s.flags = 0;
    s.heading_rate_deg_s = 0.5;
    s.rates_known = true;
    monitor.assess(s);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_AccelMonitorAssess);

// The whole minor frame through the real topology and executive: sequencer (no settle wait) +
// acquisition + heading + monitor + status + publisher, per sample.
void BM_WholePipelinePerFrame(benchmark::State& state) {
  NodeConfig config;
  config.set_reset.set_settle_us = config.set_reset.reset_settle_us = 0;
  config.mag.stuck_count = config.acc.stuck_count = 0;
  SimClock schedule;
  MonotonicClock timer;
  CheapPort port;
  TopologyPorts ports;
  ports.sensor = &port;
  ports.schedule = &schedule;
  ports.timer = &timer;
  NodeTopology node(config, ports);
  TimeNs t = 0;
  for (auto _ : state) {
    schedule.set_ns(t);
    node.executive().run_frame(t);
    t += 10 * kNsPerMs;
  }
  benchmark::DoNotOptimize(node.latest());
}
BENCHMARK(BM_WholePipelinePerFrame);

}  // namespace

BENCHMARK_MAIN();
