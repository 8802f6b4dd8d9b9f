// The executive's execution-time timer for `replay`: the CPU's time-stamp counter, scaled to
// nanoseconds, instead of clock_gettime. The executive reads its timer once per task boundary
// (N + 1 reads a frame); through the vDSO on this project's KVM guests (kvm-clock) a read costs
// 28 ns, a third of a replayed sample; rdtsc costs about 10. Only differences of its readings
// mean anything (the budgets, last_us / max_us): it is aligned with CLOCK_MONOTONIC at start-up
// but drifts from it by the calibration's error (~1e-4), so it is never a schedule clock.
// Where the counter cannot be trusted as a clock (not x86-64, or the CPU does not declare an
// invariant TSC: it would stop or change rate with power states) it reads CLOCK_MONOTONIC.
#pragma once

#include <cstdint>
#include <ctime>

#if defined(__x86_64__)
#include <cpuid.h>
#include <x86intrin.h>
#endif

#include "interfaces/clock_port.hpp"

namespace strapdown {

class TscTimer final : public ClockPort {
 public:
  // Calibrates against CLOCK_MONOTONIC over kCalibration_ns (spent once, at start-up): two
  // (clock, counter) pairs, each the counter read tightly around a clock read, so the rate is
  // known to a few 1e-5: nothing for a budget in microseconds.
  TscTimer() {
#if defined(__x86_64__)
    if (!invariant_tsc()) return;
    const Pair first = pair();
    Pair last = first;
    while ((last = pair()).ns - first.ns < kCalibration_ns) {
    }
    if (last.tsc <= first.tsc) return;
    ns_per_tick_ = static_cast<double>(last.ns - first.ns) / static_cast<double>(last.tsc - first.tsc);
    base_ns_ = last.ns;
    base_tsc_ = last.tsc;
    use_tsc_ = true;
#endif
  }

  TimeNs now_ns() override {
#if defined(__x86_64__)
    if (use_tsc_) {
      // Signed: a read on a core whose counter is a few ticks behind gives a slightly earlier time.
      const auto ticks = static_cast<std::int64_t>(__rdtsc() - base_tsc_);
      return base_ns_ + static_cast<TimeNs>(static_cast<double>(ticks) * ns_per_tick_);
    }
#endif
    return monotonic_ns();
  }
  // Not a schedule clock, but a port must sleep: on CLOCK_MONOTONIC, which it follows closely.
  void sleep_until_ns(TimeNs t_ns) override {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(t_ns / kNsPerSecond);
    ts.tv_nsec = static_cast<long>(t_ns % kNsPerSecond);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  }
  bool uses_tsc() const { return use_tsc_; }

 private:
  static constexpr TimeNs kCalibration_ns = 1'000'000;  // 1 ms

  static TimeNs monotonic_ns() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<TimeNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
  }
#if defined(__x86_64__)
  struct Pair {
    TimeNs ns;
    std::uint64_t tsc;
  };
  // The counter read on both sides of the clock read, the tightest of several tries: a try that
  // was preempted or interrupted brackets the clock read loosely and is not the one kept.
  static Pair pair() {
    Pair best{0, 0};
    std::uint64_t best_width = ~std::uint64_t{0};
    for (int i = 0; i < 16; ++i) {
      const std::uint64_t before = __rdtsc();
      const TimeNs ns = monotonic_ns();
      const std::uint64_t after = __rdtsc();
      if (after - before < best_width) {
        best_width = after - before;
        best = {ns, before + (after - before) / 2};
      }
    }
    return best;
  }
  // CPUID 0x80000007, EDX bit 8: the counter runs at a constant rate in every power state.
  static bool invariant_tsc() {
    unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
    // unsigned in GCC's <cpuid.h>, int in Clang's: compared as unsigned in both.
    if (static_cast<unsigned>(__get_cpuid_max(0x80000000u, nullptr)) < 0x80000007u) return false;
    __get_cpuid(0x80000007u, &eax, &ebx, &ecx, &edx);
    return (edx & (1u << 8)) != 0;
  }
#endif

  bool use_tsc_ = false;
  double ns_per_tick_ = 0.0;
  TimeNs base_ns_ = 0;
  std::uint64_t base_tsc_ = 0;
};

}  // namespace strapdown
