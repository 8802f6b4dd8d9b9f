#include "executive/cyclic_executive/cyclic_executive.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "platform/sim/sim_clock.hpp"

using namespace strapdown;

namespace {

class Probe final : public Runnable {
 public:
  Probe(std::string name, std::vector<std::string>& log, SimClock* burn_clock = nullptr, TimeNs burn_ns = 0)
      : burn_ns_(burn_ns), name_(std::move(name)), log_(log), burn_clock_(burn_clock) {}
  void run(const FrameContext& f) override {
    log_.push_back(name_ + std::to_string(f.frame_index));
    if (burn_clock_ != nullptr) burn_clock_->advance_ns(burn_ns_);
  }
  TimeNs burn_ns_;

 private:
  std::string name_;
  std::vector<std::string>& log_;
  SimClock* burn_clock_;
};

// Asks for `wake_ups` wake-ups, each `step_ns` after the time it runs at, every frame; logs the
// schedule-clock time of each run.
class WakingProbe final : public Runnable {
 public:
  WakingProbe(std::vector<std::string>& log, SimClock& clock, int wake_ups, TimeNs step_ns)
      : log_(log), clock_(clock), wake_ups_(wake_ups), step_ns_(step_ns) {}
  void run(const FrameContext& f) override {
    // snprintf, not string concatenation: GCC 12 warns falsely (-Wrestrict) on the latter.
    char entry[64];
    std::snprintf(entry, sizeof entry, "w%llu@%lld", static_cast<unsigned long long>(f.frame_index),
                  static_cast<long long>(clock_.now_ns()));
    log_.emplace_back(entry);
    wake_ns_ = done_ < wake_ups_ || wake_ups_ < 0 ? clock_.now_ns() + step_ns_ : kNoWakeUp;
    done_ = wake_ns_ == kNoWakeUp ? 0 : done_ + 1;
  }
  TimeNs wake_up_ns() const override { return wake_ns_; }

 private:
  std::vector<std::string>& log_;
  SimClock& clock_;
  int wake_ups_;  // < 0: forever
  TimeNs step_ns_;
  int done_ = 0;
  TimeNs wake_ns_ = kNoWakeUp;
};

// A clock that can be made to jump while the executive sleeps on it.
class JumpyClock final : public ClockPort {
 public:
  TimeNs now_ns() override { return now_; }
  void sleep_until_ns(TimeNs t) override {
    if (t > now_) now_ = t;
    if (++sleeps == jump_at) now_ += jump_by;
  }
  TimeNs now_ = 0;
  int sleeps = 0;
  int jump_at = -1;
  TimeNs jump_by = 0;
};

}  // namespace

TEST(CyclicExecutive, RunsTasksInTheirFixedOrderEveryFrame) {
  SimClock clock, timer;
  std::vector<std::string> log;
  Probe a("a", log), b("b", log), c("c", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("a", a, 100);
  e.add_task("b", b, 100);
  e.add_task("c", c, 100);
  e.run_realtime(2);
  EXPECT_EQ(log, (std::vector<std::string>{"a0", "b0", "c0", "a1", "b1", "c1"}));
}

TEST(CyclicExecutive, DivisorRunsATaskOnEveryNthFrame) {
  SimClock clock, timer;
  std::vector<std::string> log;
  Probe fast("f", log), slow("s", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("f", fast, 100);
  e.add_task("s", slow, 100, 2);
  e.run_realtime(4);
  EXPECT_EQ(log, (std::vector<std::string>{"f0", "s0", "f1", "f2", "s2", "f3"}));
}

TEST(CyclicExecutive, FramesFollowTheAbsoluteScheduleWithoutDrift) {
  SimClock clock, timer;
  std::vector<std::string> log;
  Probe a("a", log, &clock, 3 * kNsPerMs);  // each frame spends 3 ms of schedule time
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("a", a, 1e9);
  e.run_realtime(100);
  // 100 frames of 10 ms: the last starts at 990 ms and ends 3 ms later, whatever the work took.
  EXPECT_EQ(clock.now_ns(), 993 * kNsPerMs);
  EXPECT_EQ(e.frame_late_count(), 0u);
  EXPECT_EQ(e.outage_count(), 0u);
  EXPECT_EQ(e.longest_outage_ns(), 0);
}

TEST(CyclicExecutive, ComponentOverItsBudgetIsCountedAsAnOverrun) {
  SimClock clock, timer;
  std::vector<std::string> log;
  Probe slow("s", log, &timer, 600 * kNsPerUs), quick("q", log, &timer, 10 * kNsPerUs);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("slow", slow, 500);
  e.add_task("quick", quick, 50);
  e.run_realtime(5);
  EXPECT_EQ(e.overrun_count(), 5u);
  EXPECT_EQ(e.stats(0).overruns, 5u);
  EXPECT_EQ(e.stats(1).overruns, 0u);
  EXPECT_NEAR(e.stats(0).max_us, 600.0, 1e-9);
}

TEST(CyclicExecutive, LateFrameIsCountedAndTheScheduleReanchorsWithoutABurst) {
  SimClock clock, timer;
  // Frame 3 takes 3.5 periods of schedule time; the others take none.
  class Slow final : public Runnable {
   public:
    explicit Slow(SimClock& c) : clock_(c) {}
    void run(const FrameContext& f) override {
      starts.push_back(clock_.now_ns());
      if (f.frame_index == 3) clock_.advance_ns(35 * kNsPerMs);
    }
    std::vector<TimeNs> starts;

   private:
    SimClock& clock_;
  } slow(clock);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("slow", slow, 1e9);
  e.run_realtime(8);
  EXPECT_EQ(e.frame_late_count(), 1u);
  EXPECT_EQ(e.overrun_count(), 1u);
  EXPECT_EQ(e.outage_count(), 1u) << "no frame started from 30 ms to 65 ms";
  EXPECT_EQ(e.longest_outage_ns(), 35 * kNsPerMs);
  ASSERT_EQ(slow.starts.size(), 8u);
  EXPECT_EQ(slow.starts[4], 65 * kNsPerMs);  // started at once, late
  // After re-anchoring, frames are again one period apart (no catch-up burst).
  for (std::size_t i = 5; i < 8; ++i) EXPECT_EQ(slow.starts[i] - slow.starts[i - 1], 10 * kNsPerMs);
}

TEST(CyclicExecutive, ClockJumpingBackwardIsCountedAndTheScheduleRecovers) {
  JumpyClock clock;
  SimClock timer;
  std::vector<std::string> log;
  Probe a("a", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("a", a, 1e9);
  clock.jump_at = 5;
  clock.jump_by = -3 * kNsPerSecond;
  clock.now_ = 10 * kNsPerSecond;
  e.run_realtime(20);
  EXPECT_EQ(e.clock_jump_count(), 1u);
  EXPECT_EQ(e.outage_count(), 0u) << "the frames went on, only the clock stepped back";
  EXPECT_EQ(e.frame_count(), 20u);
  EXPECT_EQ(log.size(), 20u);
}

TEST(CyclicExecutive, ClockJumpingFarForwardIsCountedNotRunAsABurst) {
  JumpyClock clock;
  SimClock timer;
  std::vector<std::string> log;
  Probe a("a", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("a", a, 1e9);
  clock.jump_at = 3;
  clock.jump_by = 60 * kNsPerSecond;
  e.run_realtime(10);
  EXPECT_EQ(e.clock_jump_count(), 1u);
  EXPECT_EQ(e.frame_late_count(), 0u);
  EXPECT_EQ(log.size(), 10u);
}

TEST(CyclicExecutive, AStallIsOneOutageAsLongAsTheGapBetweenFrameStarts) {
  // A process stopped (SIGSTOP) for 60 s reads as the monotonic clock leaping forward during a
  // sleep: a clock jump by its class, and an outage of 60 s to anyone listening to the bus.
  JumpyClock clock;
  SimClock timer;
  std::vector<std::string> log;
  Probe a("a", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("a", a, 1e9);
  clock.jump_at = 3;  // the third sleep, before frame 2 (frame 1 started at 10 ms)
  clock.jump_by = 60 * kNsPerSecond;
  e.run_realtime(10);
  EXPECT_EQ(e.outage_count(), 1u);
  EXPECT_EQ(e.longest_outage_ns(), 60 * kNsPerSecond + 10 * kNsPerMs);
}

TEST(CyclicExecutive, TheLongestOfSeveralOutagesIsKept) {
  SimClock clock, timer;
  class Stalls final : public Runnable {
   public:
    explicit Stalls(SimClock& c) : clock_(c) {}
    void run(const FrameContext& f) override {
      if (f.frame_index == 2) clock_.advance_ns(50 * kNsPerMs);
      if (f.frame_index == 6) clock_.advance_ns(25 * kNsPerMs);
      if (f.frame_index == 9) clock_.advance_ns(15 * kNsPerMs);  // 15 ms between starts: not two periods
    }

   private:
    SimClock& clock_;
  } stalls(clock);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("stalls", stalls, 1e9);
  e.run_realtime(12);
  EXPECT_EQ(e.outage_count(), 2u);
  EXPECT_EQ(e.longest_outage_ns(), 50 * kNsPerMs);
}

TEST(CyclicExecutive, RefusesMoreTasksThanItsTable) {
  SimClock clock, timer;
  std::vector<std::string> log;
  Probe a("a", log);
  CyclicExecutive e(clock, timer, 100.0);
  for (std::size_t i = 0; i < CyclicExecutive::kMaxTasks; ++i) EXPECT_TRUE(e.add_task("a", a, 1));
  EXPECT_FALSE(e.add_task("a", a, 1));
}

// Issue 14 item 7: `--duration 10` took 13.1 s after a 3 s SIGSTOP when it counted frames.
TEST(CyclicExecutive, AnEndTimeEndsTheRunOnTimeEvenAfterAStall) {
  JumpyClock clock;
  SimClock timer;
  std::vector<std::string> log;
  Probe a("a", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("a", a, 1e9);
  clock.jump_at = 101;  // stopped for 3 s after frame 99 (1 s in)
  clock.jump_by = 3 * kNsPerSecond;
  e.run_realtime(0, nullptr, 10 * kNsPerSecond);
  // 1 s of frames, 3 s of silence, then the frames from 4 s to the end at 10 s.
  EXPECT_EQ(e.frame_count(), 100u + 600u);
  EXPECT_LT(clock.now_ns(), 10 * kNsPerSecond + 10 * kNsPerMs);
  EXPECT_EQ(e.outage_count(), 1u);
  EXPECT_EQ(e.longest_outage_ns(), 3 * kNsPerSecond + 10 * kNsPerMs);
}

TEST(CyclicExecutive, WithoutAStallAnEndTimeRunsEveryFrameOfTheDuration) {
  SimClock clock, timer;
  std::vector<std::string> log;
  Probe a("a", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("a", a, 1e9);
  e.run_realtime(0, nullptr, 2 * kNsPerSecond);
  EXPECT_EQ(e.frame_count(), 200u) << "frames at 0, 10, ..., 1990 ms";
  EXPECT_EQ(e.outage_count(), 0u);
}

TEST(CyclicExecutive, AStallPastTheEndTimeIsCountedAndRunsNoLateFrame) {
  JumpyClock clock;
  SimClock timer;
  std::vector<std::string> log;
  Probe a("a", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("a", a, 1e9);
  clock.jump_at = 51;  // before frame 50 (0.5 s): stopped until 5.5 s, past the end at 1 s
  clock.jump_by = 5 * kNsPerSecond;
  e.run_realtime(0, nullptr, kNsPerSecond);
  EXPECT_EQ(e.frame_count(), 50u);
  EXPECT_EQ(e.outage_count(), 1u);
  EXPECT_EQ(e.frame_late_count(), 0u);
}

TEST(CyclicExecutive, ATaskAskingForAWakeUpIsResumedAtThatTimeBeforeTheNextTaskRuns) {
  SimClock clock, timer;
  std::vector<std::string> log;
  WakingProbe w(log, clock, 2, 50 * kNsPerUs);
  Probe next("n", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("w", w, 1e6);
  e.add_task("n", next, 100);
  e.run_realtime(2);
  EXPECT_EQ(log, (std::vector<std::string>{"w0@0", "w0@50000", "w0@100000", "n0", "w1@10000000", "w1@10050000",
                                           "w1@10100000", "n1"}));
  EXPECT_EQ(e.stats(0).wake_ups, 4u);
  EXPECT_EQ(e.frame_late_count(), 0u);
}

TEST(CyclicExecutive, TheSleepBetweenATasksWakeUpsCountsInItsExecutionTime) {
  SimClock clock;  // the timer too: the sleeps are seen by it
  std::vector<std::string> log;
  WakingProbe w(log, clock, 2, 50 * kNsPerUs);
  CyclicExecutive e(clock, clock, 100.0);
  e.add_task("w", w, 99.0);
  e.run_realtime(1);
  EXPECT_DOUBLE_EQ(e.stats(0).max_us, 100.0);
  EXPECT_EQ(e.stats(0).overruns, 1u);
}

TEST(CyclicExecutive, ATaskThatKeepsAskingForWakeUpsIsCutOffAndCountedAsAnOverrun) {
  SimClock clock, timer;
  std::vector<std::string> log;
  WakingProbe w(log, clock, -1, 10 * kNsPerUs);
  Probe next("n", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("w", w, 1e6);
  e.add_task("n", next, 100);
  e.run_realtime(1);
  EXPECT_EQ(log.size(), static_cast<std::size_t>(1 + CyclicExecutive::kMaxWakeUps + 1));
  EXPECT_EQ(log.back(), "n0");  // the frame went on
  EXPECT_EQ(e.stats(0).wake_up_limit_count, 1u);
  EXPECT_EQ(e.stats(0).overruns, 1u);
  EXPECT_EQ(e.overrun_count(), 1u);
}

TEST(CyclicExecutive, ReplayFramesRunATasksWakeUpsOnTheScheduleClockToo) {
  SimClock clock, timer;
  std::vector<std::string> log;
  WakingProbe w(log, clock, 1, 50 * kNsPerUs);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("w", w, 1e6);
  clock.set_ns(7 * kNsPerSecond);
  e.run_frame(7 * kNsPerSecond);
  EXPECT_EQ(log, (std::vector<std::string>{"w0@7000000000", "w0@7000050000"}));
}

namespace {
class CountingClock final : public ClockPort {
 public:
  TimeNs now_ns() override {
    ++reads;
    return now;
  }
  void sleep_until_ns(TimeNs t) override {
    if (t > now) now = t;
  }
  TimeNs now = 0;
  int reads = 0;
};
}  // namespace

TEST(CyclicExecutive, BudgetsCostOneTimerReadPerTaskBoundarySharedByConsecutiveTasks) {
  SimClock clock;
  CountingClock timer;
  std::vector<std::string> log;
  Probe a("a", log), b("b", log), c("c", log), skipped("s", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("a", a, 100);
  e.add_task("s", skipped, 100, 2);
  e.add_task("b", b, 100);
  e.add_task("c", c, 100);
  e.run_frame(0);  // all four run
  EXPECT_EQ(timer.reads, 5);
  timer.reads = 0;
  e.run_frame(10 * kNsPerMs);  // "s" skips: three tasks, four boundaries
  EXPECT_EQ(timer.reads, 4);
}

TEST(CyclicExecutive, WithSharedStampsEachTaskIsStillTimedAlone) {
  SimClock clock, timer;
  std::vector<std::string> log;
  Probe a("a", log, &timer, 3 * kNsPerMs), b("b", log, &timer, 1 * kNsPerMs);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("a", a, 1e9);
  e.add_task("b", b, 1e9);
  e.run_frame(0);
  EXPECT_DOUBLE_EQ(e.stats(0).last_us, 3000.0);
  EXPECT_DOUBLE_EQ(e.stats(1).last_us, 1000.0);
}

TEST(CyclicExecutive, SampledTimingReadsTheTimerOnlyOnEveryNthFrameAndRunsEveryTaskEveryFrame) {
  SimClock clock;
  CountingClock timer;
  std::vector<std::string> log;
  Probe a("a", log), b("b", log);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("a", a, 100);
  e.add_task("b", b, 100);
  e.set_timing_every(4);
  for (int i = 0; i < 8; ++i) e.run_frame(i * 10 * kNsPerMs);
  EXPECT_EQ(timer.reads, 2 * 3);  // frames 0 and 4: three boundaries each
  EXPECT_EQ(log.size(), 16u);
  EXPECT_EQ(e.stats(0).runs, 8u);
  EXPECT_EQ(e.stats(0).timed_runs, 2u);
}

TEST(CyclicExecutive, ASampledFrameStillCountsAnOverBudgetTask) {
  SimClock clock, timer;
  std::vector<std::string> log;
  Probe slow("s", log, &timer, 600 * kNsPerUs);
  CyclicExecutive e(clock, timer, 100.0);
  e.add_task("slow", slow, 500);
  e.set_timing_every(3);
  for (int i = 0; i < 6; ++i) e.run_frame(i * 10 * kNsPerMs);
  EXPECT_EQ(e.stats(0).overruns, 2u);  // frames 0 and 3 are timed
  EXPECT_NEAR(e.stats(0).max_us, 600.0, 1e-9);
}
