// Cost per sample of each pipeline stage and of the whole frame (Google Benchmark).
// Figures are recorded in docs/performance.md with the machine and the command.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "components/accel_monitor/accel_monitor.hpp"
#include "components/attitude_heading/attitude_heading.hpp"
#include "topology/node_topology/node_topology.hpp"
#include "components/sensor_acquisition/sensor_acquisition.hpp"
#include "components/set_reset_sequencer/set_reset_sequencer.hpp"
#include "interfaces/frames.hpp"
#include "libraries/geomagnetic_model/geomagnetic_model.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/linux/cli/commands.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "platform/linux/tsc_timer.hpp"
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
  AccelMonitor monitor(config.monitor, config.attitude, in, out);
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

// What `strapdown replay` builds (platform/linux/cli/replay_command.cpp): a recording in physical
// units (no sequencer), the geomagnetic model loaded, the configured position (none by default,
// or one with --lat/--lon), a SimClock schedule set to each sample's time stamp, replay's timer
// for the budgets (TscTimer, every kReplayBudgetTimingEvery-th frame), and one sink every frame. The sink here does nothing: formatting the CSV
// is replay's text cost (issue 13 item 2), not the pipeline's. The samples are precomputed (one
// full heading circle, so the ring repeats without a jump), so only the node is measured.
class NullSink final : public SolutionSinkPort {
 public:
  void publish(const AttitudeSolution& solution, const NodeStatus& /*status*/) override {
    benchmark::DoNotOptimize(&solution);
  }
};

constexpr std::int64_t kRingSamples = 3600;

const std::vector<SensorSample>& recorded_ring(bool gyro) {
  static const std::vector<SensorSample> plain = [] {
    std::vector<SensorSample> ring;
    for (std::int64_t i = 0; i < kRingSamples; ++i) ring.push_back(moving_sample(i));
    return ring;
  }();
  // With a gyro the AHRS runs its full update only while it may trust gravity and the compass (not
  // turning): a steady heading, pitch and roll rocking +/-2 deg over the ring's 36 s, and the
  // rates that motion gives (Euler kinematics, small angles), never twice the same (a repeating
  // gyro is a stuck one).
  static const std::vector<SensorSample> with_gyro = [] {
    std::vector<SensorSample> ring;
    const double w = 2.0 * std::numbers::pi / static_cast<double>(kRingSamples);  // rad per sample
    for (std::int64_t i = 0; i < kRingSamples; ++i) {
      const double phase = w * static_cast<double>(i);
      const double pitch_deg = 2.0 * std::sin(phase), roll_deg = 2.0 * std::cos(phase);
      const Eigen::Matrix3d c = body_from_ned(deg_to_rad(30.0), deg_to_rad(pitch_deg), deg_to_rad(roll_deg));
      SensorSample s;
      s.mag_G = c * field_ned(0.5, 60.0, 0.0);
      s.acc_g = c * Eigen::Vector3d(0, 0, -1);
      s.gyro_present = true;
      const double rate_dps = 2.0 * w * 100.0;  // d/dt of 2 sin(phase) at 100 samples/s
      const double jitter = 1e-4 * static_cast<double>(i % 7);
      s.gyro_dps = {-rate_dps * std::sin(phase) + jitter, rate_dps * std::cos(phase) - jitter, jitter};
      ring.push_back(s);
    }
    return ring;
  }();
  return gyro ? with_gyro : plain;
}

// state.range(0): 0 no position (replay's default), 1 --lat 47.4 --lon 8.5 (declination, field
// checks, a model evaluation once a minute). state.range(1): 1 the recording has gyro columns
// (replay runs the AHRS).
void BM_ReplayPipelinePerSample(benchmark::State& state) {
  NodeConfig config;
  if (state.range(0) != 0) {
    config.position.source = PositionSource::kConfig;
    config.position.lat_deg = 47.4;
    config.position.lon_deg = 8.5;
    config.position.decimal_year = 2027.0;
  }
  auto loaded = GeomagneticModel::load(config.geomagnetic.model_name, {STRAPDOWN_MAGNETIC_DIR});
  if (!loaded.model) {
    state.SkipWithError(loaded.error.c_str());
    return;
  }
  const std::vector<SensorSample>& ring = recorded_ring(state.range(1) != 0);
  StreamedSamplePort recording;
  SimClock schedule;
  TscTimer timer;
  TopologyPorts ports;
  ports.recording = &recording;
  ports.schedule = &schedule;
  ports.timer = &timer;
  ports.budget_timing_every = cli::kReplayBudgetTimingEvery;
  ports.geomagnetic_model = loaded.model.get();
  NodeTopology node(config, ports);
  NullSink sink;
  node.add_sink(sink, 1);
  std::int64_t i = 0;
  for (auto _ : state) {
    SensorSample s = ring[static_cast<std::size_t>(i % kRingSamples)];
    s.time_ns = i * 10 * kNsPerMs;
    recording.offer(s);
    schedule.set_ns(s.time_ns);
    node.executive().run_frame(s.time_ns);
    ++i;
  }
  benchmark::DoNotOptimize(node.latest());
  // What the AHRS made of it (with gyro columns): aligned, and the heading slaved (mode 2).
  state.counters["ahrs_aligned"] = node.ahrs().attitude_aligned() ? 1 : 0;
  state.counters["heading_mode"] = static_cast<double>(node.latest().heading_mode);
}
BENCHMARK(BM_ReplayPipelinePerSample)->Args({0, 0})->Args({1, 0})->Args({0, 1});

// The floor the pipeline is compared with (issue 13: "<= 3x the bare equations"): the README's
// equations alone on the same samples -- pitch, roll, eq. 2, heading, |F|, dip -- as
// tools/replay_floor/replay_floor.c computes them: no calibration, filters, rates, validity or
// executive.
void BM_BareEquationsPerSample(benchmark::State& state) {
  const std::vector<SensorSample>& ring = recorded_ring(false);
  std::int64_t i = 0;
  for (auto _ : state) {
    const SensorSample& s = ring[static_cast<std::size_t>(i++ % kRingSamples)];
    const double mx = s.mag_G.x(), my = s.mag_G.y(), mz = s.mag_G.z();
    const double fx = s.acc_g.x(), fy = s.acc_g.y(), fz = s.acc_g.z();
    const double pitch = std::atan2(fx, std::sqrt(fy * fy + fz * fz));
    const double roll = std::atan2(-fy, -fz);
    const double xh = mx * std::cos(pitch) + (my * std::sin(roll) + mz * std::cos(roll)) * std::sin(pitch);
    const double yh = my * std::cos(roll) - mz * std::sin(roll);
    const double down = -mx * std::sin(pitch) + (my * std::sin(roll) + mz * std::cos(roll)) * std::cos(pitch);
    double heading = rad_to_deg(std::atan2(-yh, xh));
    if (heading < 0) heading += 360.0;
    const double field = std::sqrt(mx * mx + my * my + mz * mz);
    const double dip = rad_to_deg(std::atan2(down, std::sqrt(xh * xh + yh * yh)));
    benchmark::DoNotOptimize(heading);
    benchmark::DoNotOptimize(field);
    benchmark::DoNotOptimize(dip);
  }
}
BENCHMARK(BM_BareEquationsPerSample);

}  // namespace

BENCHMARK_MAIN();
