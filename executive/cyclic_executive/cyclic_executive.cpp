#include "executive/cyclic_executive/cyclic_executive.hpp"

#include <cmath>

namespace strapdown {

CyclicExecutive::CyclicExecutive(ClockPort& schedule, ClockPort& timer, double rate_Hz)
    : schedule_(schedule), timer_(timer), period_ns_(static_cast<TimeNs>(std::llround(1e9 / rate_Hz))) {}

bool CyclicExecutive::add_task(std::string_view name, Runnable& task, double budget_us, int divisor) {
  if (task_count_ == kMaxTasks || divisor < 1) return false;
  Task& t = tasks_[task_count_++];
  t.runnable = &task;
  t.divisor = divisor;
  t.stats.name = name;
  t.stats.budget_us = budget_us;
  return true;
}

void CyclicExecutive::run_frame(TimeNs frame_time_ns) {
  FrameContext frame{frame_index_, frame_time_ns, to_seconds(period_ns_)};
  // One timer read per task boundary: a task's end is the next one's start (the loop's few
  // instructions in between are counted to the next task). Skipped tasks cost no read, nor do
  // the frames that set_timing_every leaves untimed.
  const bool timed = timing_every_ == 1 || frame_index_ % timing_every_ == 0;
  TimeNs start_ns = timed ? timer_.now_ns() : 0;
  for (std::size_t i = 0; i < task_count_; ++i) {
    Task& t = tasks_[i];
    if (t.divisor != 1 && frame_index_ % static_cast<std::uint64_t>(t.divisor) != 0) continue;
    t.runnable->run(frame);
    // A task waiting on the hardware asks to be woken: sleep on the schedule clock (the core is
    // free meanwhile) and resume it before any later task, which may need what it produces. A
    // task that keeps asking is cut off after kMaxWakeUps and counted as an overrun, so a frame
    // always ends.
    int wake_ups = 0;
    for (TimeNs wake_ns = t.runnable->wake_up_ns(); wake_ns != kNoWakeUp; wake_ns = t.runnable->wake_up_ns()) {
      if (wake_ups == kMaxWakeUps) {
        ++t.stats.wake_up_limit_count;
        ++t.stats.overruns;
        ++overrun_count_;
        break;
      }
      ++wake_ups;
      schedule_.sleep_until_ns(wake_ns);
      t.runnable->run(frame);
    }
    t.stats.wake_ups += static_cast<std::uint64_t>(wake_ups);
    ++t.stats.runs;
    if (!timed) continue;
    // The elapsed time includes the sleeps: it is how long the task held the frame.
    const TimeNs end_ns = timer_.now_ns();
    const double elapsed_us = static_cast<double>(end_ns - start_ns) * 1e-3;
    start_ns = end_ns;
    t.stats.last_us = elapsed_us;
    if (elapsed_us > t.stats.max_us) t.stats.max_us = elapsed_us;
    t.stats.total_us += elapsed_us;
    ++t.stats.timed_runs;
    if (elapsed_us > t.stats.budget_us) {
      ++t.stats.overruns;
      ++overrun_count_;
    }
  }
  ++frame_index_;
}

void CyclicExecutive::run_realtime(std::uint64_t frames, const std::atomic<bool>* stop, TimeNs end_ns) {
  // A second call continues the schedule of the first instead of starting a frame at once.
  TimeNs next_ns = scheduled_ ? next_ns_ : schedule_.now_ns();
  TimeNs previous_start_ns = scheduled_ ? previous_start_ns_ : next_ns;
  scheduled_ = true;
  const std::uint64_t end = frames == 0 ? 0 : frame_index_ + frames;
  while ((end == 0 || frame_index_ < end) && !(stop != nullptr && stop->load()) && (end_ns == 0 || next_ns < end_ns)) {
    // The next frame more than a period away means the clock went backward since the last frame
    // (sleeping until then would stall the node): count it and re-anchor on now.
    if (next_ns - schedule_.now_ns() > period_ns_) {
      ++clock_jump_count_;
      next_ns = schedule_.now_ns();
      previous_start_ns = next_ns;
    }
    schedule_.sleep_until_ns(next_ns);
    const TimeNs now_ns = schedule_.now_ns();
    const TimeNs gap_ns = now_ns - previous_start_ns;
    if (frame_index_ > 0 && gap_ns > 2 * period_ns_) {
      ++outage_count_;
      if (gap_ns > longest_outage_ns_) longest_outage_ns_ = gap_ns;
    }
    // Woke up (after a stall) at or past the end: the outage is counted, no frame runs late.
    if (end_ns != 0 && now_ns >= end_ns) break;
    if (now_ns < previous_start_ns || now_ns - next_ns > kNsPerSecond) {
      ++clock_jump_count_;
      next_ns = now_ns;
    } else if (now_ns - next_ns > period_ns_) {
      ++frame_late_count_;
      ++overrun_count_;
      next_ns = now_ns;
    }
    previous_start_ns = now_ns;
    run_frame(next_ns);
    next_ns += period_ns_;
    next_ns_ = next_ns;
    previous_start_ns_ = previous_start_ns;
  }
}

}  // namespace strapdown
