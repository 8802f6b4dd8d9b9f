// calibration_store: arbitrary bytes in both storage slots through CalibrationStore::load(), then
// a commit that may fail the way media fail (layout: calibration_store_fuzz_input.hpp).
// Invariants:
//  - every slot has a status with a reason text; a slot is valid only if its record validates,
//    names this sensor, and re-serialises (encode) to exactly the bytes stored;
//  - no valid slot: load() is false and the active table is the identity with calibrated=false;
//    otherwise the active table is the valid slot with the newer sequence number -- a rejected
//    slot's content never becomes active;
//  - a commit that fails leaves the active table unchanged, now and after a restart (a reload of
//    the same storage, and after a power cut); one that succeeds changes nothing until run(),
//    then activates exactly the committed record, which a restart finds again.
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "components/calibration_store/calibration_store.hpp"
#include "tests/fuzz/calibration_store_fuzz_input.hpp"
#include "tests/fuzz/fuzz_check.hpp"
#include "tests/support/ram_storage.hpp"

using namespace strapdown;
using namespace strapdown::fuzz_input;
namespace img = strapdown::calibration_image;

namespace {

using Image = std::array<std::uint8_t, img::kImageBytes>;

Image image_of(const CalibrationRecord& r, std::uint32_t sequence) {
  Image out{};
  img::encode(r, sequence, out);
  return out;
}

// Tables compared through the serialiser (bit-exact doubles) plus the flag it does not store.
bool same_table(const Calibration& a, const Calibration& b) {
  CalibrationRecord ra, rb;
  ra.table = a;
  rb.table = b;
  return image_of(ra, 0) == image_of(rb, 0) && a.calibrated == b.calibrated;
}

bool is_identity(const Calibration& t) { return same_table(t, Calibration{}); }

bool newer(std::uint32_t a, std::uint32_t b) { return static_cast<std::int32_t>(a - b) > 0; }

void fix_crc(std::vector<std::uint8_t>& slot) {
  if (slot.size() < img::kImageBytes) return;
  const std::size_t n = img::kHeaderBytes + img::kPayloadBytes;
  const auto crc = static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), slot.data(), static_cast<uInt>(n)));
  for (int i = 0; i < 4; ++i) slot[n + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(crc >> (8 * i));
}

struct Snapshot {
  bool loaded;
  Calibration table;
};

Snapshot reload(testing::RamStorage& ram, const char* sensor) {
  CalibrationStore store(ram, sensor);
  const bool loaded = store.load();
  return {loaded, store.active()};
}

void check_slot(const CalibrationStore& store, StorageSlot s, const std::vector<std::uint8_t>& bytes, bool present,
                bool fail_read, const char* sensor) {
  const SlotInfo& info = store.slot(s);
  const char* why = slot_status_text(info.status);
  FUZZ_CHECK(why != nullptr && std::strcmp(why, "?") != 0, "slot %c: status %d has no reason", slot_letter(s),
             static_cast<int>(info.status));
  if (fail_read) {
    FUZZ_CHECK(info.status == SlotStatus::kReadError, "slot %c: failed read gives '%s'", slot_letter(s), why);
    return;
  }
  if (!present) {
    FUZZ_CHECK(info.status == SlotStatus::kMissing, "slot %c: absent slot gives '%s'", slot_letter(s), why);
    return;
  }
  if (info.status != SlotStatus::kValid) return;
  // A format-1 slot (before the compass swing) is shorter, and re-serialises as format 2.
  const bool current_format = bytes.size() > 4 && bytes[4] == img::kFormatVersion && bytes[5] == 0;
  const std::size_t image_bytes = current_format ? img::kImageBytes : img::kImageBytesV1;
  FUZZ_CHECK(bytes.size() >= image_bytes, "slot %c: valid from %zu bytes", slot_letter(s), bytes.size());
  FUZZ_CHECK(info.record.sensor() == sensor, "slot %c: valid for another sensor", slot_letter(s));
  FUZZ_CHECK(img::validate(info.record.table) == nullptr, "slot %c: valid but fails validation: %s", slot_letter(s),
             img::validate(info.record.table));
  FUZZ_CHECK(info.record.table.calibrated, "slot %c: valid but not calibrated", slot_letter(s));
  if (!current_format) return;
  const Image again = image_of(info.record, info.sequence);
  FUZZ_CHECK(std::equal(again.begin(), again.end(), bytes.begin()), "slot %c: valid record re-serialises differently",
             slot_letter(s));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < kPrefixBytes) return 0;
  const std::uint8_t flags = data[0];
  const std::size_t rest = size - kPrefixBytes;
  const std::size_t a_size = std::min({static_cast<std::size_t>(data[1] | (data[2] << 8)), rest,
                                       testing::RamStorage::kSlotBytes});
  const std::size_t fault_at = 2u * data[3];
  const std::uint8_t* a_begin = data + kPrefixBytes;
  const std::uint8_t* b_begin = a_begin + a_size;
  const std::size_t b_size = std::min(static_cast<std::size_t>(data + size - b_begin), testing::RamStorage::kSlotBytes);
  std::vector<std::uint8_t> a(a_begin, a_begin + a_size), b(b_begin, b_begin + b_size);
  if ((flags & kFixCrcA) != 0) fix_crc(a);
  if ((flags & kFixCrcB) != 0) fix_crc(b);
  const bool a_present = (flags & kSlotA) != 0, b_present = (flags & kSlotB) != 0;
  const bool fail_read = (flags & kFailRead) != 0;
  const char* sensor = (flags & kOtherSensor) != 0 ? kOtherSensorId : kSensor;

  testing::RamStorage ram;
  if (a_present) ram.write_slot(StorageSlot::kA, a);
  if (b_present) ram.write_slot(StorageSlot::kB, b);
  ram.make_durable();
  // What a restart sees before the commit (without a read fault).
  const Snapshot baseline = reload(ram, sensor);

  // --- load ---
  CalibrationStore store(ram, sensor);
  ram.faults.fail_read = fail_read;
  const bool loaded = store.load();
  ram.faults.fail_read = false;
  check_slot(store, StorageSlot::kA, a, a_present, fail_read, sensor);
  check_slot(store, StorageSlot::kB, b, b_present, fail_read, sensor);
  const SlotInfo& sa = store.slot(StorageSlot::kA);
  const SlotInfo& sb = store.slot(StorageSlot::kB);
  const bool a_valid = sa.status == SlotStatus::kValid, b_valid = sb.status == SlotStatus::kValid;
  FUZZ_CHECK(loaded == (a_valid || b_valid) && loaded == store.has_active_slot(), "load() %d with slots %d %d",
             loaded, a_valid, b_valid);
  FUZZ_CHECK(!store.swap_pending(), "swap pending after load");
  FUZZ_CHECK(store.active_record().sensor() == sensor, "active record for another sensor");
  if (!loaded) {
    FUZZ_CHECK(is_identity(store.active()) && !store.active().calibrated, "no valid slot, but a non-identity table");
  } else {
    const SlotInfo& winner = store.slot(store.active_slot());
    const SlotInfo& other = store.slot(other_slot(store.active_slot()));
    FUZZ_CHECK(winner.status == SlotStatus::kValid, "active slot %c is not valid", slot_letter(store.active_slot()));
    FUZZ_CHECK(other.status != SlotStatus::kValid || !newer(other.sequence, winner.sequence),
               "older slot won: %u over %u", winner.sequence, other.sequence);
    FUZZ_CHECK(same_table(store.active(), winner.record.table), "active table is not the winning slot's");
    FUZZ_CHECK(store.active_sequence() == winner.sequence, "active sequence");
  }

  // --- commit, perhaps failing ---
  const Calibration before = store.active();
  CalibrationRecord next;
  next.table.hard_iron_G = {0.01, -0.02, 0.03};
  next.table.soft_iron(0, 0) = 1.05;
  next.method = CalibrationMethod::kEllipsoid;
  next.sample_count = 1234;
  const auto fault = static_cast<Fault>(flags >> kFaultShift);
  if (fault == kTornWrite) ram.faults.fail_write_at_byte = fault_at;
  if (fault == kDiskFull) {
    ram.faults.disk_full_at_byte = fault_at;
    ram.faults.truncate_on_failed_write = true;
  }
  if (fault == kSyncFail) ram.faults.fail_sync = true;
  const CommitResult result = store.commit(next);
  ram.faults = {};
  // Slots whose content is unknown (unreadable at load) may hold the newest calibration: no blind write.
  FUZZ_CHECK(!fail_read || result == CommitResult::kSlotUnreadable, "commit after unreadable slots: %s",
             commit_result_text(result));
  FUZZ_CHECK(same_table(store.active(), before), "commit (%s) changed the active table before run()",
             commit_result_text(result));
  FrameContext frame{};
  if (result != CommitResult::kOk) {
    FUZZ_CHECK(!store.swap_pending(), "failed commit left a swap pending");
    store.run(frame);
    FUZZ_CHECK(same_table(store.active(), before), "failed commit (%s) changed the active table",
               commit_result_text(result));
    // A sync that failed may still have reached the medium; anything else must not survive a restart.
    // A torn write that keeps the old tail can make a damaged slot whole again when the bytes it
    // did write equal the ones they replaced (say a flipped magic rewritten): the slot's own old,
    // CRC-intact calibration is then found at restart -- never the new table, never a mix.
    Calibration failed_table = next.table;
    failed_table.calibrated = true;
    if (result != CommitResult::kSyncFail) {
      const Snapshot r = reload(ram, sensor);
      const bool unchanged = r.loaded == baseline.loaded && same_table(r.table, baseline.table);
      FUZZ_CHECK(unchanged || (fault == kTornWrite && r.loaded && !same_table(r.table, failed_table)),
                 "failed commit (%s) changes the table at restart", commit_result_text(result));
    }
    ram.power_loss();
    const Snapshot r = reload(ram, sensor);
    FUZZ_CHECK(r.loaded == baseline.loaded && same_table(r.table, baseline.table),
               "failed commit (%s) changes the table after a power cut", commit_result_text(result));
    return 0;
  }
  FUZZ_CHECK(store.swap_pending(), "commit ok but nothing staged");
  store.run(frame);
  Calibration want = next.table;
  want.calibrated = true;
  FUZZ_CHECK(same_table(store.active(), want), "committed table not active after run()");
  FUZZ_CHECK(!store.swap_pending(), "swap still pending after run()");
  const Snapshot r = reload(ram, sensor);
  FUZZ_CHECK(r.loaded && same_table(r.table, want), "committed table lost at restart");
  ram.power_loss();
  const Snapshot p = reload(ram, sensor);
  FUZZ_CHECK(p.loaded && same_table(p.table, want), "committed (synced) table lost after a power cut");
  return 0;
}
