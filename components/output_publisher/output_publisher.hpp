// output_publisher: hands the newest gated solution and the node status to the output ports
// (solution.csv, the console line, CAN), each at its own divisor of the frame rate.
#pragma once

#include <array>
#include <cstdint>

#include "interfaces/node_status.hpp"
#include "interfaces/queues.hpp"
#include "interfaces/runnable.hpp"
#include "interfaces/solution_sink_port.hpp"

namespace strapdown {

class OutputPublisher final : public Runnable {
 public:
  static constexpr std::size_t kMaxSinks = 4;
  // status: gathered by the topology's status task just before this one; the publisher stamps
  // it with the flags of the solution it is sent with (NodeStatus::flags is this component's).
  // tap: when wired, the solution as published each frame (for the calibration service).
  OutputPublisher(SolutionQueue& in, NodeStatus& status, PublishedSolutionTapQueue* tap = nullptr);

  // Start-up only.
  bool add_sink(SolutionSinkPort& sink, int divisor);
  void run(const FrameContext& frame) override;
  const AttitudeSolution& latest() const { return latest_; }

  // Telemetry (the one shape every component has).
  struct Counters {
    std::uint64_t published = 0;  // frames a solution went to the sinks
    std::uint64_t stale = 0;      // of them with no new solution: sent flagged no-sample, invalid
    std::uint64_t before_first = 0;  // frames before the first solution (nothing sent)
    // What the users were told, whatever decided it (the compass-only gates or the AHRS):
    std::uint64_t heading_invalid = 0;   // of the published, heading not valid
    std::uint64_t attitude_invalid = 0;  // of the published, pitch/roll not valid
  };
  const Counters& counters() const { return counters_; }

 private:
  struct Sink {
    SolutionSinkPort* port = nullptr;
    int divisor = 1;
  };
  SolutionQueue& in_;
  NodeStatus& status_;
  PublishedSolutionTapQueue* tap_;
  std::array<Sink, kMaxSinks> sinks_{};
  std::size_t sink_count_ = 0;
  AttitudeSolution latest_{};
  bool have_latest_ = false;
  Counters counters_{};
};

}  // namespace strapdown
