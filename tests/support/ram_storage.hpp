// Test support: a StoragePort in RAM that can fail the way real media fail. Each slot has a live
// copy (what reads see) and a durable copy (what survives power_loss()); sync() makes the live
// copy durable. Faults: a write that stops at any byte offset (torn write), a disk that fills at
// a byte offset, a sync that fails, a read that fails.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "interfaces/storage_port.hpp"

namespace strapdown::testing {

class RamStorage final : public StoragePort {
 public:
  static constexpr std::size_t kSlotBytes = 512;

  struct Faults {
    std::optional<std::size_t> fail_write_at_byte;  // bytes [0, N) are written, then kWriteFail
    std::optional<std::size_t> disk_full_at_byte;   // same effect, modelling ENOSPC
    bool truncate_on_failed_write = false;  // false: the bytes past the stop keep their old value
    bool fail_sync = false;
    bool fail_read = false;
  };
  Faults faults;

  std::size_t slot_capacity_bytes() const override { return kSlotBytes; }

  StorageError read_slot(StorageSlot slot, std::span<std::uint8_t> buffer, std::size_t& bytes_read) override {
    bytes_read = 0;
    if (faults.fail_read) return StorageError::kReadFail;
    const Slot& s = live_[index(slot)];
    if (!s.present) return StorageError::kMissing;
    bytes_read = std::min(buffer.size(), s.size);
    std::copy_n(s.bytes.begin(), bytes_read, buffer.begin());
    return StorageError::kNone;
  }

  StorageError write_slot(StorageSlot slot, std::span<const std::uint8_t> image) override {
    if (image.size() > kSlotBytes) return StorageError::kTooLarge;
    Slot& s = live_[index(slot)];
    std::size_t stop = image.size();
    if (faults.fail_write_at_byte) stop = std::min(stop, *faults.fail_write_at_byte);
    if (faults.disk_full_at_byte) stop = std::min(stop, *faults.disk_full_at_byte);
    std::copy_n(image.begin(), stop, s.bytes.begin());
    s.present = true;
    ++writes_;
    if (stop < image.size()) {
      s.size = faults.truncate_on_failed_write ? stop : std::max(s.size, stop);
      return StorageError::kWriteFail;
    }
    s.size = image.size();
    return StorageError::kNone;
  }

  StorageError sync(StorageSlot slot) override {
    if (faults.fail_sync) return StorageError::kSyncFail;
    durable_[index(slot)] = live_[index(slot)];
    return StorageError::kNone;
  }

  // Everything not synced is lost, as after a power cut.
  void power_loss() { live_ = durable_; }
  // Direct access for corrupting a slot in tests (applies to live and durable copies).
  std::span<std::uint8_t> bytes(StorageSlot slot) { return {live_[index(slot)].bytes.data(), live_[index(slot)].size}; }
  void make_durable() { durable_ = live_; }
  void set_size(StorageSlot slot, std::size_t size) { live_[index(slot)].size = size; }
  int write_count() const { return writes_; }

 private:
  struct Slot {
    std::array<std::uint8_t, kSlotBytes> bytes{};
    std::size_t size = 0;
    bool present = false;
  };
  static std::size_t index(StorageSlot s) { return static_cast<std::size_t>(s); }
  std::array<Slot, 2> live_{};
  std::array<Slot, 2> durable_{};
  int writes_ = 0;
};

}  // namespace strapdown::testing
