// tsc_timer: replay's budget timer measures what CLOCK_MONOTONIC measures.
#include "platform/linux/tsc_timer.hpp"

#include <gtest/gtest.h>

#include "platform/linux/monotonic_clock.hpp"

using namespace strapdown;

TEST(TscTimer, AnIntervalReadsAsLongAsOnTheMonotonicClock) {
  TscTimer timer;
  MonotonicClock monotonic;
  const TimeNs t0 = timer.now_ns(), m0 = monotonic.now_ns();
  monotonic.sleep_until_ns(m0 + 20 * kNsPerMs);
  const TimeNs t1 = timer.now_ns(), m1 = monotonic.now_ns();
  // The same interval to 1 % (the calibration is good to ~1e-4; the reads are not simultaneous).
  EXPECT_NEAR(static_cast<double>(t1 - t0), static_cast<double>(m1 - m0), 0.01 * static_cast<double>(m1 - m0));
}

TEST(TscTimer, ItStartsAlignedWithTheMonotonicClock) {
  TscTimer timer;
  MonotonicClock monotonic;
  EXPECT_NEAR(static_cast<double>(timer.now_ns()), static_cast<double>(monotonic.now_ns()), 1e6);  // within 1 ms
}

TEST(TscTimer, SuccessiveReadsNeverGoBackward) {
  TscTimer timer;
  TimeNs last = timer.now_ns();
  for (int i = 0; i < 100000; ++i) {
    const TimeNs now = timer.now_ns();
    ASSERT_GE(now, last);
    last = now;
  }
}
