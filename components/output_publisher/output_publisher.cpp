#include "components/output_publisher/output_publisher.hpp"

namespace strapdown {

OutputPublisher::OutputPublisher(SolutionQueue& in, NodeStatus& status, PublishedSolutionTapQueue* tap)
    : in_(in), status_(status), tap_(tap) {}

bool OutputPublisher::add_sink(SolutionSinkPort& sink, int divisor) {
  if (sink_count_ == kMaxSinks || divisor < 1) return false;
  sinks_[sink_count_++] = {&sink, divisor};
  return true;
}

void OutputPublisher::run(const FrameContext& frame) {
  if (const AttitudeSolution* solution = in_.front_latest(); solution != nullptr) {
    latest_ = *solution;  // the one copy: it is re-sent, flagged, when nothing new comes
    in_.pop_front();
    have_latest_ = true;
  } else if (have_latest_) {
    // Nothing new reached us: say so rather than repeat the old solution as valid.
    latest_.flags |= flag::kNoSample;
    latest_.heading_valid = latest_.heading_true_valid = latest_.attitude_valid = false;
    ++counters_.stale;
  }
  if (!have_latest_) {
    ++counters_.before_first;
    return;
  }
  ++counters_.published;
  if (!latest_.heading_valid) ++counters_.heading_invalid;
  if (!latest_.attitude_valid) ++counters_.attitude_invalid;
  // The status describes the frame it is sent in: the flags of this very solution.
  status_.flags = latest_.flags;
  if (tap_ != nullptr) tap_->push(latest_);
  for (std::size_t i = 0; i < sink_count_; ++i) {
    // No integer division for a sink of every frame (replay's; a 64-bit div is tens of cycles).
    const int divisor = sinks_[i].divisor;
    if (divisor == 1 || frame.frame_index % static_cast<std::uint64_t>(divisor) == 0) {
      sinks_[i].port->publish(latest_, status_);
    }
  }
}

}  // namespace strapdown
