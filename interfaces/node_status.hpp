// Node health: counters that only grow, and the condition flags of the frame it is sent in.
// Gathered once per frame by the topology's status task from NodeTopology::counters(), just
// before output_publisher hands it to the sinks; kept apart from the per-sample solution so that
// timing noise (an overrun) never makes two replays of the same input differ.
#pragma once

#include <cstdint>

#include "interfaces/flags.hpp"

namespace strapdown {

struct NodeStatus {
  FlagWord flags = 0;                   // output_publisher: flags of the solution sent with it
  std::uint32_t overrun_count = 0;      // component over budget, or frame late
  std::uint32_t frame_late_count = 0;   // frames that started after their slot
  std::uint32_t clock_jump_count = 0;   // schedule clock moved backward or far forward
  std::uint32_t outage_count = 0;       // no frame started for more than two periods (a consumer saw silence)
  std::int64_t longest_outage_ns = 0;   // the longest of them, between two frame starts
  std::uint32_t queue_overflow_count = 0;
  std::uint32_t missed_sample_count = 0;
  std::uint32_t can_tx_drop_count = 0;
  std::uint32_t can_rx_error_count = 0;
  std::uint32_t can_bus_off_count = 0;
  double set_reset_offset_mG[3] = {0, 0, 0};  // tracked sensor+amplifier offset, field-equivalent
  bool overrun = false;                 // an overrun in the last status period
  bool queue_overflow = false;
};

}  // namespace strapdown
