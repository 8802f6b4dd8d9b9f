// Test support: a CAN port in memory. Sent frames are kept (with the send time from an optional
// clock); frames to receive are queued by the test; the next sends can be made to fail.
#pragma once

#include <deque>
#include <vector>

#include "interfaces/can_port.hpp"

namespace strapdown::testing {

class MemoryCanPort final : public CanPort {
 public:
  explicit MemoryCanPort(ClockPort* clock = nullptr) : clock_(clock) {}
  CanSendResult send(const CanFrame& frame) override {
    if (fail_next_ > 0) {
      --fail_next_;
      fail_with_ == CanSendResult::kDroppedFull ? ++counters_.tx_drop_full : ++counters_.tx_error;
      return fail_with_;
    }
    CanFrame f = frame;
    f.timestamp_ns = clock_ != nullptr ? clock_->now_ns() : 0;
    sent.push_back(f);
    ++counters_.tx_frames;
    return CanSendResult::kOk;
  }
  bool receive(CanFrame& out) override {
    if (inbox.empty()) return false;
    out = inbox.front();
    inbox.pop_front();
    ++counters_.rx_frames;
    return true;
  }
  CanPortCounters counters() const override { return counters_; }
  void fail_next(int n, CanSendResult how) {
    fail_next_ = n;
    fail_with_ = how;
  }
  std::vector<CanFrame> sent_with_id(std::uint32_t id) const {
    std::vector<CanFrame> out;
    for (const CanFrame& f : sent) {
      if (f.id == id) out.push_back(f);
    }
    return out;
  }

  std::vector<CanFrame> sent;
  std::deque<CanFrame> inbox;
  CanPortCounters counters_{};

 private:
  ClockPort* clock_;
  int fail_next_ = 0;
  CanSendResult fail_with_ = CanSendResult::kDroppedFull;
};

inline CanFrame frame_of(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

}  // namespace strapdown::testing
