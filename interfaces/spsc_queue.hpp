// Fixed-capacity single-producer / single-consumer queue: the only way components talk.
//
// Storage is an in-place array, so a queue costs nothing after construction. The producer and
// the consumer may run on different threads (acquire/release indices), but in the cyclic
// executive both run on one thread in a fixed order. Loss is never silent: a push that does not
// fit is counted, whichever policy the queue declares.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace strapdown {

enum class OverflowPolicy {
  kDropNewest,     // push fails and the new message is discarded (commands, events)
  kReplaceLatest,  // the newest queued message is overwritten (samples: the newest value wins)
};

template <typename T, std::size_t Capacity, OverflowPolicy Policy = OverflowPolicy::kDropNewest>
class SpscQueue {
  static_assert(Capacity >= 1, "a queue holds at least one message");

 public:
  static constexpr std::size_t kCapacity = Capacity;
  static constexpr OverflowPolicy kPolicy = Policy;

  // Returns false when the queue was full. Under kReplaceLatest the message still lands (it
  // replaces the newest queued one), but the loss of the replaced message is counted and false
  // is returned so the producer can tell.
  bool push(const T& message) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    if (head - tail == Capacity) {
      overflow_count_.fetch_add(1, std::memory_order_relaxed);
      if constexpr (Policy == OverflowPolicy::kReplaceLatest) {
        slots_[(head - 1) % Capacity] = message;
      }
      return false;
    }
    slots_[head % Capacity] = message;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // push without the copy, for a producer that builds its message in place (a 280-byte solution
  // copied into the queue was a measurable part of a frame: docs/performance.md): claim() gives
  // the slot push() would write -- on a full queue the newest message's, which is replaced --
  // and commit() publishes it, returning what push() would (false, and counted, when it replaced
  // one). The slot holds an old message until the producer writes it: it must write all of it.
  // Only for kReplaceLatest, where a push always lands. One claim, then one commit.
  T& claim() {
    static_assert(Policy == OverflowPolicy::kReplaceLatest, "under kDropNewest a full queue has no slot to claim");
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    // Decided here, not at commit(): a consumer on another thread may pop in between, and the
    // slot written is the one claimed.
    claim_replaces_ = head - tail == Capacity;
    return slots_[(claim_replaces_ ? head - 1 : head) % Capacity];
  }
  bool commit() {
    if (claim_replaces_) {
      overflow_count_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
    return true;
  }

  bool pop(T& out) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    if (head == tail) return false;
    out = slots_[tail % Capacity];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Drains the queue and keeps only the newest message (for consumers that want the latest value).
  bool pop_latest(T& out) {
    bool any = false;
    while (pop(out)) any = true;
    return any;
  }

  // pop_latest without the copy, for a stage that amends a message and passes it on: drops every
  // message but the newest and returns that one in place (nullptr when empty); it stays queued,
  // and the consumer's to read and change, until pop_front(). The producer never writes that
  // slot meanwhile: it fills only slots past the newest, and a full kReplaceLatest queue
  // overwrites its newest slot, which is not the oldest (hence Capacity >= 2).
  T* front_latest() {
    static_assert(Capacity >= 2, "a message held in place needs a second slot for the producer");
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    if (head == tail) return nullptr;
    if (head - tail > 1) tail_.store(head - 1, std::memory_order_release);
    return &slots_[(head - 1) % Capacity];
  }
  // Releases the message front_latest() returned.
  void pop_front() { tail_.store(tail_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  std::size_t size() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  bool empty() const { return size() == 0; }
  std::uint32_t overflow_count() const { return overflow_count_.load(std::memory_order_relaxed); }

 private:
  std::array<T, Capacity> slots_{};
  std::atomic<std::size_t> head_{0};  // next slot to write (producer)
  std::atomic<std::size_t> tail_{0};  // next slot to read (consumer)
  std::atomic<std::uint32_t> overflow_count_{0};
  bool claim_replaces_ = false;  // producer's: the claimed slot replaces the newest message
};

}  // namespace strapdown
