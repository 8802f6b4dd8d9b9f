// calibration_store: the active calibration, persisted as a validated, checksummed table in two
// slots (A/B) of a StoragePort, in the manner of cFE table services.
//
// Slot image (little-endian), format version 2 (written) or 1 (still read):
//   0  u32 magic 'SDCL'      4  u16 format version    6  u16 reserved (0)
//   8  u32 sequence number  12  u32 payload length (exactly the version's payload size)
//  16  payload                                        16+len  u32 CRC-32 (zlib) of bytes [0, 16+len)
// Version 2's payload is version 1's (312 bytes) followed by the compass swing (72 bytes): the
// five deviation coefficients and how they were made. A version-1 slot loads with no deviation.
// Commit writes the slot that does not hold the active table, syncs it, reads it back, and only
// then stages it; the executive's first task of the next frame swaps it in (run()). At start-up
// the valid slot, made for this sensor, with the highest sequence number wins; none -> the
// identity table with calibrated = false (the node flags kUncalibrated).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "interfaces/calibration.hpp"
#include "interfaces/calibration_record.hpp"
#include "interfaces/runnable.hpp"
#include "interfaces/storage_port.hpp"

namespace strapdown {

enum class SlotStatus : std::uint8_t {
  kValid, kMissing, kEmpty, kReadError, kTruncated, kBadMagic, kBadVersion, kBadLength, kBadCrc,
  kImplausible, kWrongSensor, kBadPadding,
};
const char* slot_status_text(SlotStatus s);

namespace calibration_image {
inline constexpr std::uint32_t kMagic = 0x4C434453u;  // "SDCL" little-endian
inline constexpr std::uint16_t kFormatVersion = 2;        // what encode() writes
inline constexpr std::uint16_t kFormatVersionV1 = 1;      // before the compass swing: still loads
inline constexpr std::size_t kHeaderBytes = 16;
inline constexpr std::size_t kPayloadBytesV1 = 312;
inline constexpr std::size_t kPayloadBytes = kPayloadBytesV1 + 72;
inline constexpr std::size_t kCrcBytes = 4;
inline constexpr std::size_t kImageBytes = kHeaderBytes + kPayloadBytes + kCrcBytes;
inline constexpr std::size_t kImageBytesV1 = kHeaderBytes + kPayloadBytesV1 + kCrcBytes;

struct Decoded {
  SlotStatus status = SlotStatus::kMissing;
  std::uint16_t version = 0;    // of the image read (meaningful once the header was read)
  std::uint32_t sequence = 0;
  CalibrationRecord record{};   // meaningful for kValid, kWrongSensor and kImplausible
};
// Writes the image into out (at least kImageBytes); returns its size.
std::size_t encode(const CalibrationRecord& record, std::uint32_t sequence, std::span<std::uint8_t> out);
Decoded decode(std::span<const std::uint8_t> bytes, std::string_view expected_sensor_id);
// The cFE-style validation function: finite, plausible values (nullptr when fine, else why not).
const char* validate(const Calibration& table);
}  // namespace calibration_image

struct SlotInfo {
  SlotStatus status = SlotStatus::kMissing;
  StorageError storage_error = StorageError::kNone;
  std::uint32_t sequence = 0;
  CalibrationRecord record{};
};

class CalibrationStore final : public CalibrationSource, public CalibrationCommitPort, public Runnable {
 public:
  CalibrationStore(StoragePort& storage, std::string_view sensor_id);
  CalibrationStore(const CalibrationStore&) = delete;
  CalibrationStore& operator=(const CalibrationStore&) = delete;

  // Start-up (before the executive runs): reads both slots and activates the winner at once.
  // Returns true when a valid slot was found.
  bool load();

  // Persists a new table (non-real-time: called from the command line or a background step).
  // On success the table is staged and becomes active at the next run(); on any failure the
  // active table is untouched and the slot that failed is treated as invalid.
  CommitResult commit(const CalibrationRecord& record) override;

  // First task of every frame: swaps a staged table in, between frames.
  void run(const FrameContext& frame) override;

  const Calibration& active() const override { return records_[active_index_.load(std::memory_order_acquire)].table; }
  const CalibrationRecord& active_record() const { return records_[active_index_.load(std::memory_order_acquire)]; }
  bool has_active_slot() const { return active_slot_valid_; }
  bool base_record(CalibrationRecord& out) const override {
    if (!has_active_slot()) return false;
    out = active_record();
    return true;
  }
  StorageSlot active_slot() const { return active_slot_; }
  std::uint32_t active_sequence() const { return active_sequence_; }
  bool swap_pending() const { return pending_.load(std::memory_order_acquire); }
  const SlotInfo& slot(StorageSlot s) const { return slots_[static_cast<std::size_t>(s)]; }
  std::string_view sensor_id() const { return {sensor_id_.data()}; }
  struct Counters {
    std::uint32_t swap_count = 0;  // committed tables swapped in between frames
  };
  const Counters& counters() const { return counters_; }

 private:
  SlotInfo read_slot(StorageSlot s);

  StoragePort& storage_;
  std::array<char, kSensorIdBytes> sensor_id_{};
  std::array<SlotInfo, 2> slots_{};
  // The active/inactive pair: the pipeline reads records_[active_index_]; commit writes only the
  // other one, and only while no swap is pending.
  std::array<CalibrationRecord, 2> records_{};
  std::atomic<int> active_index_{0};
  std::atomic<bool> pending_{false};
  bool active_slot_valid_ = false;
  bool slot_unread_ = false;  // load() could not read a slot: commit() refuses until the next load()
  StorageSlot active_slot_ = StorageSlot::kA;
  std::uint32_t active_sequence_ = 0;
  StorageSlot pending_slot_ = StorageSlot::kA;
  std::uint32_t pending_sequence_ = 0;
  Counters counters_{};
  // A whole slot, padding included (the padding must read back as zeros), up to this size.
  static constexpr std::size_t kMaxSlotBytes = 512;
  static_assert(kMaxSlotBytes >= calibration_image::kImageBytes);
  std::array<std::uint8_t, kMaxSlotBytes> buffer_{};
};

}  // namespace strapdown
