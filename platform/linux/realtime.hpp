// What a real-time Linux node does before its loop starts (config [realtime]): lock every page in
// RAM (mlockall, so no page fault stalls a frame), pre-fault the stack the loop will use, pin the
// process to chosen CPUs, and run under SCHED_FIFO at a fixed priority. Each step is optional; a
// step the process lacks the privilege for is reported with what to grant (the unit file's
// AmbientCapabilities / LimitRTPRIO / LimitMEMLOCK), and the node runs on without it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace strapdown {

struct RealtimeSettings {
  int fifo_priority = 0;             // 1-99: SCHED_FIFO at this priority; 0: the default scheduler
  std::vector<int> cpu_affinity;     // CPUs to run on; empty: any
  bool lock_memory = false;          // mlockall(MCL_CURRENT | MCL_FUTURE)
  std::uint32_t prefault_stack_kB = 0;  // touch this much stack now so the loop never faults on it
  std::uint32_t timer_slack_ns = 1000;  // how late the kernel may wake a sleep (prctl); 0: its default
};

struct RealtimeOutcome {
  std::vector<std::string> applied;   // one line per step that took effect
  std::vector<std::string> refused;   // one line per step that did not, with the cause and the fix
};

// Applies `settings` to the calling process (its thread and every thread it starts later).
RealtimeOutcome apply_realtime(const RealtimeSettings& settings);

}  // namespace strapdown
