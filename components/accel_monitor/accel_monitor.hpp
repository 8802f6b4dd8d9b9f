// accel_monitor: flags the heading invalid while the tilt reference is corrupted.
// Independent gates, each its own flag bit:
//   accel gate: | |a| - 1 g | > accel_threshold_g   (linear accelerations, gusts, pull-ups)
//   turn gate:  |heading rate| > turn_rate_threshold_deg_s   (coordinated turns, which the
//               accel gate misses: a standard-rate turn at 60 kt raises |a| by only 1.3 %)
// The heading becomes valid again only after every gate, and every other heading-invalidating
// condition, has been quiet for hold_time_s.
#pragma once

#include "interfaces/queues.hpp"
#include "libraries/motion_gates/motion_gates.hpp"
#include "libraries/node_config/node_config.hpp"
#include "interfaces/runnable.hpp"

namespace strapdown {

class AccelMonitor final : public Runnable {
 public:
  AccelMonitor(const MonitorConfig& config, SolutionQueue& in, SolutionQueue& out);
  void run(const FrameContext& frame) override;

  // Applies the gates and the hold time to one solution (used by run and by tests).
  void assess(AttitudeSolution& solution);

 private:
  SolutionQueue& in_;
  SolutionQueue& out_;
  MotionGates gates_;
  TimeNs hold_ns_;
  bool started_ = false;
  TimeNs last_disturbed_ns_ = 0;  // last time anything made the heading invalid
};

}  // namespace strapdown
