// Measures the latency from a sensor sample to its frames leaving write(): wraps the output sink
// (the CAN publisher), and after each publish records now - the sample's time stamp, both on the
// node's clock. A fixed histogram (10 us bins to 100 ms): recording allocates nothing. The
// topology puts it between output_publisher and the CAN publisher when asked (strapdown run).
#pragma once

#include <array>
#include <cstdint>

#include "interfaces/clock_port.hpp"
#include "interfaces/solution_sink_port.hpp"

namespace strapdown {

class LatencyProbe final : public SolutionSinkPort {
 public:
  static constexpr TimeNs kBinNs = 10 * kNsPerUs;
  static constexpr std::size_t kBins = 10000;

  LatencyProbe(SolutionSinkPort& inner, ClockPort& clock) : inner_(inner), clock_(clock) {}

  void publish(const AttitudeSolution& solution, const NodeStatus& status) override {
    inner_.publish(solution, status);
    const TimeNs latency_ns = clock_.now_ns() - solution.time_ns;
    std::size_t bin = latency_ns < 0 ? 0 : static_cast<std::size_t>(latency_ns / kBinNs);
    if (bin >= kBins) bin = kBins - 1;
    ++histogram_[bin];
    ++count_;
  }

  std::uint64_t count() const { return count_; }
  // Upper edge of the bin holding the q-quantile, microseconds.
  double quantile_us(double q) const;

 private:
  SolutionSinkPort& inner_;
  ClockPort& clock_;
  std::array<std::uint32_t, kBins> histogram_{};
  std::uint64_t count_ = 0;
};

}  // namespace strapdown
