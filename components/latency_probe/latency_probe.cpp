#include "components/latency_probe/latency_probe.hpp"

namespace strapdown {

double LatencyProbe::quantile_us(double q) const {
  const auto target = static_cast<std::uint64_t>(q * static_cast<double>(count_));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < kBins; ++i) {
    seen += histogram_[i];
    if (seen > target) return static_cast<double>((static_cast<TimeNs>(i) + 1) * kBinNs) * 1e-3;
  }
  return static_cast<double>(kBins * kBinNs) * 1e-3;
}

}  // namespace strapdown
