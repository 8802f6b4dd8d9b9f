// Writes the calibration_store fuzz target's seed corpus (tests/fuzz/corpus/calibration_store/)
// from images made by the store itself: a calibration committed through CalibrationStore onto
// RAM storage, read back from its slots, wrapped in the fuzz input layout.
//   calibration_store_seeds DIR
#include <cstdio>
#include <string>
#include <vector>

#include "components/calibration_store/calibration_store.hpp"
#include "tests/fuzz/calibration_store_fuzz_input.hpp"
#include "tests/support/ram_storage.hpp"

using namespace strapdown;
using namespace strapdown::fuzz_input;
using Bytes = std::vector<std::uint8_t>;

namespace {

Bytes slot_bytes(testing::RamStorage& ram, StorageSlot s) {
  const auto b = ram.bytes(s);
  return {b.begin(), b.end()};
}

// Two commits: slot A holds sequence 1, slot B sequence 2 (the newer).
void make_images(Bytes& a, Bytes& b, const char* sensor) {
  testing::RamStorage ram;
  CalibrationStore store(ram, sensor);
  store.load();
  CalibrationRecord rec;
  rec.table.hard_iron_G = {0.05, -0.03, 0.01};
  rec.table.soft_iron << 1.02, 0.01, 0.0, 0.01, 0.98, 0.0, 0.0, 0.0, 1.0;
  rec.method = CalibrationMethod::kEllipsoid;
  rec.acc_method = CalibrationMethod::kLevel;
  rec.made_unix_s = 1767225600;
  rec.sample_count = 2000;
  rec.rms_residual_mG = 1.5;
  rec.coverage_pct = 80.0;
  rec.field_G = 0.5;
  store.commit(rec);
  store.run({});
  rec.table.hard_iron_G.x() = 0.06;
  store.commit(rec);
  store.run({});
  a = slot_bytes(ram, StorageSlot::kA);
  b = slot_bytes(ram, StorageSlot::kB);
}

bool write_seed(const std::string& dir, const char* name, std::uint8_t flags, std::uint8_t fault_byte, const Bytes& a,
                const Bytes& b) {
  Bytes out = {flags, static_cast<std::uint8_t>(a.size()), static_cast<std::uint8_t>(a.size() >> 8), fault_byte};
  out.insert(out.end(), a.begin(), a.end());
  out.insert(out.end(), b.begin(), b.end());
  const std::string path = dir + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return false;
  const bool ok = std::fwrite(out.data(), 1, out.size(), f) == out.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  Bytes a, b, other_a, other_b;
  make_images(a, b, kSensor);
  make_images(other_a, other_b, kOtherSensorId);
  Bytes bad_crc = b;
  bad_crc[40] ^= 0x01;
  Bytes truncated(a.begin(), a.begin() + 100);
  const Bytes erased(332, 0xFF), none;
  const std::uint8_t both = kSlotA | kSlotB;
  bool ok = true;
  ok &= write_seed(dir, "valid_a_only", kSlotA, 0, a, none);
  ok &= write_seed(dir, "valid_both_b_newer", both, 0, a, b);
  ok &= write_seed(dir, "valid_a_bad_crc_b", both, 0, a, bad_crc);
  ok &= write_seed(dir, "valid_a_fix_crc_b", both | kFixCrcB, 0, a, bad_crc);
  ok &= write_seed(dir, "wrong_sensor", both, 0, other_a, other_b);
  ok &= write_seed(dir, "truncated_a_erased_b", both, 0, truncated, erased);
  ok &= write_seed(dir, "missing_both", 0, 0, none, none);
  ok &= write_seed(dir, "read_fails", both | kFailRead, 0, a, b);
  ok &= write_seed(dir, "torn_commit", both | (kTornWrite << kFaultShift), 50, a, b);
  ok &= write_seed(dir, "disk_full_commit", kSlotA | (kDiskFull << kFaultShift), 8, a, none);
  ok &= write_seed(dir, "sync_fails_commit", both | (kSyncFail << kFaultShift), 0, a, b);
  return ok ? 0 : 1;
}
