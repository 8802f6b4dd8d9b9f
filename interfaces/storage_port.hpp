// Non-volatile storage with two independent slots (A/B), the shape avionics uses for tables that
// must never be lost: a writer updates one slot while the other still holds the last good copy.
// The port moves bytes only; what the bytes mean (magic, sequence, CRC) is the calibration
// store's business. Every failure is a returned value, never an exception or an abort.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace strapdown {

enum class StorageSlot : std::uint8_t { kA = 0, kB = 1 };

inline constexpr StorageSlot other_slot(StorageSlot s) { return s == StorageSlot::kA ? StorageSlot::kB : StorageSlot::kA; }
inline constexpr char slot_letter(StorageSlot s) { return s == StorageSlot::kA ? 'A' : 'B'; }

enum class StorageError : std::uint8_t {
  kNone = 0,
  kMissing,     // the slot (or the whole medium, e.g. the file) was never written
  kReadFail,    // the medium exists but could not be read
  kWriteFail,   // the write stopped part-way (I/O error, disk full, power cut)
  kSyncFail,    // written, but the medium did not confirm it durable (fsync failed)
  kTooLarge,    // the image does not fit the slot
};

inline constexpr const char* storage_error_text(StorageError e) {
  switch (e) {
    case StorageError::kNone: return "ok";
    case StorageError::kMissing: return "missing";
    case StorageError::kReadFail: return "read failed";
    case StorageError::kWriteFail: return "write failed";
    case StorageError::kSyncFail: return "sync (fsync) failed";
    case StorageError::kTooLarge: return "image larger than the slot";
  }
  return "?";
}

class StoragePort {
 public:
  virtual ~StoragePort() = default;
  // The largest image one slot holds, bytes.
  virtual std::size_t slot_capacity_bytes() const = 0;
  // Reads at most buffer.size() bytes from the start of the slot. A slot shorter than the
  // buffer (a truncated file) is not an error: bytes_read says how much there was.
  virtual StorageError read_slot(StorageSlot slot, std::span<std::uint8_t> buffer, std::size_t& bytes_read) = 0;
  // Replaces the slot's content. On failure the slot may hold any mix of old and new bytes.
  virtual StorageError write_slot(StorageSlot slot, std::span<const std::uint8_t> image) = 0;
  // Returns only when what write_slot wrote is durable (fsync for files).
  virtual StorageError sync(StorageSlot slot) = 0;
};

}  // namespace strapdown
