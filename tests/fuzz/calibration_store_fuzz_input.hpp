// The calibration_store fuzz target's input layout, shared with its seed generator.
//   byte 0  flags: bit 0 slot A present, bit 1 slot B present, bit 2 / bit 3 recompute the CRC of
//           slot A / B (so mutations reach the payload checks behind the CRC), bit 4 every read
//           fails at load, bit 5 the store expects another sensor id, bits 6-7 the fault of the
//           commit that follows the load (0 none, 1 write stops at the fault byte keeping the old
//           tail, 2 disk full at the fault byte truncating the slot, 3 sync fails)
//   byte 1-2  length of slot A's bytes, little-endian (clamped to what follows and to a slot)
//   byte 3    fault byte offset / 2
//   then slot A's bytes, then slot B's bytes (clamped to a slot)
#pragma once

#include <cstdint>

namespace strapdown::fuzz_input {
inline constexpr std::uint8_t kSlotA = 1, kSlotB = 2, kFixCrcA = 4, kFixCrcB = 8, kFailRead = 16, kOtherSensor = 32;
inline constexpr int kFaultShift = 6;
enum Fault : std::uint8_t { kNoFault = 0, kTornWrite = 1, kDiskFull = 2, kSyncFail = 3 };
inline constexpr std::size_t kPrefixBytes = 4;
inline constexpr const char* kSensor = "strapdown-0001";
inline constexpr const char* kOtherSensorId = "strapdown-0002";
}  // namespace strapdown::fuzz_input
