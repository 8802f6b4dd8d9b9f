// The ellipsoid fit of 300 samples (algebraic start + Levenberg-Marquardt): target < 5 ms.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "libraries/calibrator/calibrator.hpp"
#include "interfaces/frames.hpp"

namespace {

std::vector<strapdown::HeldSample> tumble_samples(std::size_t n) {
  using namespace strapdown;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.49e-3);  // Table 1 total, gauss rms
  Eigen::Matrix3d soft;
  soft << 1.10, 0.05, -0.03, 0.05, 0.92, 0.04, -0.03, 0.04, 1.05;
  const Eigen::Vector3d hard(0.40, -0.35, 0.25);
  const Eigen::Vector3d field = field_ned(0.5, 60.0, 0.0);
  std::vector<HeldSample> out;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix3d cbn = body_from_ned(3.14159 * angle(rng), 1.4 * angle(rng), 3.14159 * angle(rng));
    HeldSample s;
    s.mag_G = soft * (cbn * field) + hard + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    s.acc_g = cbn * Eigen::Vector3d(0, 0, -1);
    out.push_back(s);
  }
  return out;
}

void BM_EllipsoidFit300Samples(benchmark::State& state) {
  const std::vector<strapdown::HeldSample> samples = tumble_samples(300);
  strapdown::CalibratorOptions options;
  options.expected_field_G = 0.5;
  bool accepted = true;
  for (auto _ : state) {
    const strapdown::FitResult r = strapdown::calibration_fit::fit(samples, options, strapdown::CalibrationRecord{});
    accepted = accepted && r.accepted;
    benchmark::DoNotOptimize(r.record.table.hard_iron_G);
  }
  if (!accepted) state.SkipWithError("the benchmark's fit was rejected");
}
BENCHMARK(BM_EllipsoidFit300Samples)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
