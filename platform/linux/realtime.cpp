#include "platform/linux/realtime.hpp"

#include <sched.h>
#include <sys/prctl.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace strapdown {
namespace {

std::string errno_text(int error) { return std::strerror(error); }

// Touches `bytes` of stack below the caller's frame, so those pages are resident (and, after
// mlockall, locked) before the loop needs them. noinline: the array must live in its own frame.
[[gnu::noinline]] void prefault_stack(std::uint32_t kB) {
  constexpr std::size_t kChunk = 4096;
  volatile unsigned char page[kChunk];
  page[0] = 1;
  if (kB > 4) prefault_stack(kB - 4);
  page[kChunk - 1] = page[0];
}

}  // namespace

RealtimeOutcome apply_realtime(const RealtimeSettings& s) {
  RealtimeOutcome out;
  // Always, and not reported: a sleeping thread under the default scheduler wakes up to its timer
  // slack late (50 us by default), as long again as the strap's settle wake-up itself. SCHED_FIFO
  // has no slack anyway. It cannot fail for a value this size.
  if (s.timer_slack_ns > 0) prctl(PR_SET_TIMERSLACK, static_cast<unsigned long>(s.timer_slack_ns));
  if (s.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      out.applied.push_back("memory locked (mlockall)");
    } else {
      const int e = errno;
      out.refused.push_back("mlockall: " + errno_text(e) +
                            (e == EPERM || e == ENOMEM
                                 ? " (needs CAP_IPC_LOCK or a large enough RLIMIT_MEMLOCK: LimitMEMLOCK=infinity "
                                   "in the unit, or run as root)"
                                 : ""));
    }
  }
  if (s.prefault_stack_kB > 0) {
    prefault_stack(s.prefault_stack_kB);
    out.applied.push_back("stack pre-faulted (" + std::to_string(s.prefault_stack_kB) + " kB)");
  }
  if (!s.cpu_affinity.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    std::string list;
    for (int cpu : s.cpu_affinity) {
      CPU_SET(cpu, &set);
      if (!list.empty()) list.push_back(',');
      list.append(std::to_string(cpu));
    }
    if (sched_setaffinity(0, sizeof set, &set) == 0) {
      out.applied.push_back("CPU affinity " + list);
    } else {
      const int e = errno;
      out.refused.push_back("CPU affinity " + list + ": " + errno_text(e) +
                            (e == EINVAL ? " (no such CPU online, or excluded by the cgroup's cpuset)" : ""));
    }
  }
  if (s.fifo_priority > 0) {
    sched_param param{};
    param.sched_priority = s.fifo_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &param) == 0) {
      out.applied.push_back("SCHED_FIFO priority " + std::to_string(s.fifo_priority));
    } else {
      const int e = errno;
      out.refused.push_back("SCHED_FIFO priority " + std::to_string(s.fifo_priority) + ": " + errno_text(e) +
                            (e == EPERM ? " (needs CAP_SYS_NICE or RLIMIT_RTPRIO >= the priority: "
                                          "AmbientCapabilities=CAP_SYS_NICE or LimitRTPRIO= in the unit, "
                                          "or run as root); running under SCHED_OTHER"
                                        : ""));
    }
  }
  return out;
}

}  // namespace strapdown
