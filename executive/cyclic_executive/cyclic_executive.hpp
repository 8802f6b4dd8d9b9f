// cyclic_executive: runs the components in a fixed order every minor frame, times each one
// against its budget, and keeps the schedule on absolute times (no drift, no catch-up bursts).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string_view>

#include "interfaces/clock_port.hpp"
#include "interfaces/runnable.hpp"

namespace strapdown {

struct TaskStats {
  std::string_view name;
  double budget_us = 0.0;
  double last_us = 0.0;
  double max_us = 0.0;
  double total_us = 0.0;                   // of the timed runs (their mean: total_us / timed_runs)
  std::uint64_t runs = 0;
  std::uint64_t timed_runs = 0;            // of them timed against the budget (all, unless sampled)
  std::uint32_t overruns = 0;
  std::uint64_t wake_ups = 0;              // times the task was resumed after a requested wake-up
  std::uint32_t wake_up_limit_count = 0;   // frames it asked for more than kMaxWakeUps (an overrun)
};

class CyclicExecutive {
 public:
  static constexpr std::size_t kMaxTasks = 16;
  // Wake-ups one task may ask for in one frame (the set/reset sequencer needs at most two).
  static constexpr int kMaxWakeUps = 8;

  // schedule: the frame clock (sleeps happen on it). timer: measures execution time; on the
  // node both are CLOCK_MONOTONIC, in replay the schedule clock is the recording's.
  CyclicExecutive(ClockPort& schedule, ClockPort& timer, double rate_Hz);

  // Start-up only. `divisor`: the task runs on frames whose index is a multiple of it.
  bool add_task(std::string_view name, Runnable& task, double budget_us, int divisor = 1);
  // Start-up only. Times the tasks against their budgets on every `frames`-th frame only
  // (last_us, max_us, budget overruns from those; every frame runs every task all the same).
  // 1, the default, times every frame: the live node. `replay`, whose timings are of the
  // replaying computer and reach no output, samples: a timer read costs as much as a
  // component's work (docs/performance.md). Values < 1 are taken as 1.
  void set_timing_every(int frames) { timing_every_ = frames < 1 ? 1 : static_cast<std::uint64_t>(frames); }
  std::uint64_t timing_every() const { return timing_every_; }

  // Runs one frame scheduled at frame_time_ns (replay calls this at each recorded time stamp).
  // A task that asks for a wake-up (Runnable::wake_up_ns) is resumed at that time, after a sleep
  // on the schedule clock, before the next task runs.
  void run_frame(TimeNs frame_time_ns);

  // Runs frames on the schedule clock until `frames` have run (0 = forever), stop is set, or the
  // next frame would start at or after `end_ns` on the schedule clock (0 = no end time): a run
  // that was stopped or starved still ends on time, with the frames it could not run missing.
  // A frame that starts more than one period late is counted and the schedule re-anchors on
  // now (missed frames are skipped, not run in a burst); a clock that jumps backward or more
  // than a second forward is counted and re-anchored the same way, whether the jump happens
  // during a sleep or between frames. Either way forward (a late frame, a forward jump: the
  // process stopped, starved or suspended) is also an outage: no frame started for longer than
  // two periods. Outages are what a bus consumer sees as silence, so they are counted with the
  // longest gap, however they are classified above.
  void run_realtime(std::uint64_t frames, const std::atomic<bool>* stop = nullptr, TimeNs end_ns = 0);

  std::size_t task_count() const { return task_count_; }
  const TaskStats& stats(std::size_t index) const { return tasks_[index].stats; }
  std::uint64_t frame_count() const { return frame_index_; }
  std::uint32_t overrun_count() const { return overrun_count_; }
  std::uint32_t frame_late_count() const { return frame_late_count_; }
  std::uint32_t clock_jump_count() const { return clock_jump_count_; }
  std::uint32_t outage_count() const { return outage_count_; }
  // The longest time between two frame starts that was an outage (0 when there was none).
  TimeNs longest_outage_ns() const { return longest_outage_ns_; }
  TimeNs period_ns() const { return period_ns_; }
  double period_s() const { return to_seconds(period_ns_); }

 private:
  struct Task {
    Runnable* runnable = nullptr;
    int divisor = 1;
    TaskStats stats;
  };
  ClockPort& schedule_;
  ClockPort& timer_;
  TimeNs period_ns_;
  std::array<Task, kMaxTasks> tasks_{};
  std::size_t task_count_ = 0;
  std::uint64_t frame_index_ = 0;
  std::uint64_t timing_every_ = 1;
  bool scheduled_ = false;          // run_realtime has run: next_ns_ holds the next frame's start
  TimeNs next_ns_ = 0;
  TimeNs previous_start_ns_ = 0;
  std::uint32_t overrun_count_ = 0;
  std::uint32_t frame_late_count_ = 0;
  std::uint32_t clock_jump_count_ = 0;
  std::uint32_t outage_count_ = 0;
  TimeNs longest_outage_ns_ = 0;
};

}  // namespace strapdown
