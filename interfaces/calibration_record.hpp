// A calibration with how it was made (what the store persists and the calibrator fills), and the
// outcome of committing one. Shared by the calibration store (components/calibration_store), the
// calibrator (libraries/calibrator) and calibration over CAN, so none includes another's header.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "interfaces/calibration.hpp"

namespace strapdown {

enum class CalibrationMethod : std::uint8_t { kNone = 0, kPlanar = 1, kEllipsoid = 2, kLevel = 3, kManual = 4, kAlignment = 5 };

inline const char* calibration_method_name(CalibrationMethod m) {
  switch (m) {
    case CalibrationMethod::kNone: return "none";
    case CalibrationMethod::kPlanar: return "planar";
    case CalibrationMethod::kEllipsoid: return "ellipsoid";
    case CalibrationMethod::kLevel: return "level";
    case CalibrationMethod::kManual: return "manual";
    case CalibrationMethod::kAlignment: return "alignment";
  }
  return "?";
}

inline constexpr std::size_t kSensorIdBytes = 32;  // NUL-padded; at most 31 characters

// A calibration and how it was made.
struct CalibrationRecord {
  Calibration table{};
  std::array<char, kSensorIdBytes> sensor_id{};   // the sensor identity it was made for
  CalibrationMethod method = CalibrationMethod::kNone;        // of the magnetometer part
  CalibrationMethod acc_method = CalibrationMethod::kNone;    // of the accelerometer/tilt part
  std::int64_t made_unix_s = 0;       // when
  std::uint32_t sample_count = 0;     // how many samples the magnetometer fit used
  double rms_residual_mG = 0.0;       // of that fit
  double coverage_pct = 0.0;          // of the sphere of field directions
  double field_G = 0.0;               // radius the fit mapped the field to
  // The compass swing that gave table.deviation (format 2; zero in a format-1 store).
  std::int64_t swing_made_unix_s = 0;
  std::uint32_t swing_points = 0;          // headings the fit used
  double swing_rms_residual_deg = 0.0;     // after correction, at those headings
  double swing_max_residual_deg = 0.0;

  std::string_view sensor() const {
    const auto end = std::find(sensor_id.begin(), sensor_id.end(), '\0');
    return {sensor_id.data(), static_cast<std::size_t>(end - sensor_id.begin())};
  }
  void set_sensor(std::string_view id) {  // truncated to 31 characters
    sensor_id.fill('\0');
    std::copy_n(id.begin(), std::min(id.size(), kSensorIdBytes - 1), sensor_id.begin());
  }
};

// kSlotUnreadable: a slot could not be read at load(), so it may hold the newest calibration;
// writing blind could overwrite it (or lose to its sequence number at the next start-up).
enum class CommitResult : std::uint8_t { kOk, kInvalidTable, kSwapPending, kWriteFail, kSyncFail, kReadBackMismatch, kSlotUnreadable };

inline const char* commit_result_text(CommitResult r) {
  switch (r) {
    case CommitResult::kOk: return "committed";
    case CommitResult::kInvalidTable: return "table fails validation; not written";
    case CommitResult::kSwapPending: return "a previous commit is still waiting to be swapped in";
    case CommitResult::kWriteFail: return "storage write failed; previous calibration kept";
    case CommitResult::kSyncFail: return "storage sync (fsync) failed; previous calibration kept";
    case CommitResult::kReadBackMismatch: return "slot read back differs from what was written; previous calibration kept";
    case CommitResult::kSlotUnreadable: return "a slot could not be read at start-up; not written, so the calibration it may hold is kept";
  }
  return "?";
}

// What calibration over CAN needs of the calibration store (components/calibration_store):
// the record a new fit builds on, and a commit. Called from the service's worker thread, never
// from the cyclic loop (a commit writes and syncs a file).
class CalibrationCommitPort {
 public:
  virtual ~CalibrationCommitPort() = default;
  // The active record when a valid stored calibration is in use; false (out untouched) otherwise.
  virtual bool base_record(CalibrationRecord& out) const = 0;
  virtual CommitResult commit(const CalibrationRecord& record) = 0;
};

}  // namespace strapdown
