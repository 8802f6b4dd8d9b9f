#include "components/latency_probe/latency_probe.hpp"

#include <gtest/gtest.h>

#include "platform/sim/sim_clock.hpp"

using namespace strapdown;

namespace {
class NullSink final : public SolutionSinkPort {
 public:
  void publish(const AttitudeSolution&, const NodeStatus&) override { ++calls; }
  int calls = 0;
};
}  // namespace

TEST(LatencyProbe, PassesEverySolutionOnAndRecordsSampleToWriteLatency) {
  SimClock clock;
  NullSink inner;
  LatencyProbe probe(inner, clock);
  AttitudeSolution s;
  NodeStatus status;
  // 99 samples 200 us old when written, one 5 ms old.
  for (int i = 0; i < 100; ++i) {
    clock.set_ns(kNsPerSecond + i * 10 * kNsPerMs);
    s.time_ns = clock.now_ns() - (i == 50 ? 5 * kNsPerMs : 200 * kNsPerUs);
    probe.publish(s, status);
  }
  EXPECT_EQ(inner.calls, 100);
  EXPECT_EQ(probe.count(), 100u);
  EXPECT_NEAR(probe.quantile_us(0.5), 210.0, 1e-9);   // the bin [200, 210) us
  EXPECT_NEAR(probe.quantile_us(0.995), 5010.0, 1e-9);
}

TEST(LatencyProbe, LatenciesBeyondTheHistogramLandInTheLastBin) {
  SimClock clock;
  NullSink inner;
  LatencyProbe probe(inner, clock);
  AttitudeSolution s;
  clock.set_ns(10 * kNsPerSecond);
  s.time_ns = 0;
  probe.publish(s, NodeStatus{});
  EXPECT_NEAR(probe.quantile_us(0.5), 100000.0, 1e-9);
}
