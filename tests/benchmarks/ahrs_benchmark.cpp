// Cost of one AHRS update per sample, both candidate filters (issue 10 target: <= 1 us), and of
// the component's whole step (weights, gates, slaving, Euler output). Google Benchmark; figures
// in docs/performance.md.
#include <benchmark/benchmark.h>

#include <cmath>

#include "components/ahrs/ahrs.hpp"
#include "interfaces/frames.hpp"

using namespace strapdown;

namespace {

// A moving, gravity-aided, heading-slaved input: every branch of the update runs.
ahrs::FilterInput input(std::int64_t i) {
  ahrs::FilterInput in;
  in.gyro_rad_s = {0.01 * std::sin(0.01 * static_cast<double>(i)), 0.002, 0.05};
  in.dt_s = 0.01;
  in.down_body = Eigen::Vector3d(0.01, -0.02, 1.0).normalized();
  in.gravity_weight = 0.9;
  in.have_heading = true;
  in.heading_rad = 0.3;
  return in;
}

void BM_MekfUpdate(benchmark::State& state) {
  ahrs::MekfFilter f;
  f.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.05, 0.05, 0.03);
  std::int64_t i = 0;
  for (auto _ : state) {
    f.update(input(i++));
    benchmark::DoNotOptimize(f.attitude());
  }
}
BENCHMARK(BM_MekfUpdate);

void BM_MahonyUpdate(benchmark::State& state) {
  ahrs::MahonyFilter f;
  std::int64_t i = 0;
  for (auto _ : state) {
    f.update(input(i++));
    benchmark::DoNotOptimize(f.attitude());
  }
}
BENCHMARK(BM_MahonyUpdate);

// The component's step on a compass-chain solution (queues bypassed).
void BM_AhrsComponentStep(benchmark::State& state) {
  NodeConfig config;
  config.ahrs.filter = state.range(0) == 0 ? AhrsFilterKind::kMekf : AhrsFilterKind::kMahony;
  SolutionQueue in, out;
  Ahrs ahrs(config.ahrs, config.attitude, config.monitor, in, out);
  AttitudeSolution s;
  s.gyro_present = true;
  s.acc_g = {0, 0, -1};
  s.mag_cal_G = field_ned(0.5, 60.0, 0.0);
  s.heading_valid = true;
  std::int64_t i = 0;
  for (auto _ : state) {
    AttitudeSolution x = s;
    x.time_ns = i * 10 * kNsPerMs;
    x.gyro_dps = {0.1 * std::sin(0.01 * static_cast<double>(i)), 0.0, 0.05};
    ++i;
    ahrs.process(x);
    benchmark::DoNotOptimize(x);
  }
  state.SetLabel(state.range(0) == 0 ? "mekf" : "mahony");
}
BENCHMARK(BM_AhrsComponentStep)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
