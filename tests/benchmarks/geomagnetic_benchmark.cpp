// Cost of one geomagnetic model evaluation (WMM2025 through GeographicLib), as the geomagnetic
// monitor does it when the position moves or once a minute (Google Benchmark).
#include <benchmark/benchmark.h>

#include <cstdio>

#include "libraries/geomagnetic_model/geomagnetic_model.hpp"

namespace {

void BM_Wmm2025Evaluation(benchmark::State& state) {
  auto loaded = strapdown::GeomagneticModel::load("wmm2025", {STRAPDOWN_MAGNETIC_DIR});
  if (!loaded.model) {
    state.SkipWithError(loaded.error.c_str());
    return;
  }
  double lat = -45.0;
  for (auto _ : state) {
    const strapdown::GeomagneticField f = loaded.model->evaluate(2026.9, lat, 170.0, 1000.0);
    benchmark::DoNotOptimize(f);
    lat = lat > 80.0 ? -80.0 : lat + 0.37;  // a new place every call: no caching helps
  }
}
BENCHMARK(BM_Wmm2025Evaluation);

}  // namespace

BENCHMARK_MAIN();
