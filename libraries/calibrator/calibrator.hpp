// calibrator: hard/soft-iron and leveling calibration from samples taken while the unit is
// swung, tumbled or left at rest. Collection (add) is bounded work per sample and never
// allocates, so it may run beside the loop; the fit runs outside the cyclic loop (command line or
// a non-real-time step) and the loop never waits for it.
//
// Methods:
//   planar    the note's method, from a level swing: hard iron = centre of the (x, y) ellipse;
//             soft iron = rotate by the ellipse's axis angle (45 deg in the note), scale the major
//             axis to the minor, rotate back. z is left uncorrected -- the baseline.
//   ellipsoid algebraic least-squares ellipsoid, then Levenberg-Marquardt on offset + symmetric
//             matrix, radius held at the expected field strength when known.
//   level     accelerometer offset (or 2-axis tilt-sensor zero) from a rest on a level surface.
//   alignment the rotation from magnetometer to accelerometer axes, from a tumble: the angle
//             between gravity and the field (the dip) is the same at every attitude, so the
//             rotation that makes it constant is the misalignment. Uses the base record's iron
//             correction, so run it after an ellipsoid fit.
#pragma once

#include <Eigen/Core>
#include <array>
#include <bitset>
#include <span>
#include <string>

#include "interfaces/calibration_record.hpp"
#include "interfaces/messages.hpp"

namespace strapdown {

struct CalibratorOptions {
  CalibrationMethod method = CalibrationMethod::kEllipsoid;
  double expected_field_G = 0.0;      // Earth field strength here; 0 = unknown (fit finds it)
  double separation_fraction = 0.11;  // keep a sample >= this x field radius from every held one
  double timeout_s = 30.0;            // no new sample for this long ends the collection
  // Ellipsoid/planar fits with an rms residual above this are rejected. 0 (the default): relative
  // to this sensor and this field, 3 x the measured noise + 1 % of the field strength.
  double max_rms_residual_mG = 0.0;
  // The sensor's noise per axis, mG; Calibrator::fit fills it from the samples it was offered
  // (0 = unknown: the acceptance then allows the field-relative part only).
  double measured_noise_mG = 0.0;
  bool two_axis_tilt = false;         // level: zero the 2-axis tilt sensor instead of the accelerometer
};

struct HeldSample {
  Eigen::Vector3d mag_G{0, 0, 0};
  Eigen::Vector3d acc_g{0, 0, -1};
  double tilt_pitch_deg = 0.0;
  double tilt_roll_deg = 0.0;
};

enum class CollectionState : std::uint8_t { kCollecting, kFull, kTimedOut };

struct FitQuality {
  std::size_t sample_count = 0;
  double rms_residual_mG = 0.0;    // |corrected field| - radius, rms
  double noise_mG = 0.0;           // the sensor's measured noise per axis (second differences)
  double residual_limit_mG = 0.0;  // the acceptance limit the residual was judged against
  double fitted_radius_G = 0.0;    // radius of the raw data (before any constraint)
  double radius_G = 0.0;           // radius the correction maps the field to
  double expected_field_G = 0.0;   // 0 = not given
  double eigen_min = 1.0;          // of the soft-iron matrix
  double eigen_max = 1.0;
  double condition = 1.0;          // eigen_max / eigen_min
  double coverage_pct = 0.0;       // ellipsoid: sphere cells; planar: heading sectors
  double pitch_span_deg = 0.0;     // range of pitch over the samples
  double roll_span_deg = 0.0;
  double planarity = 0.0;          // sqrt(smallest / largest variance) of the field samples
  int iterations = 0;              // Levenberg-Marquardt
  double misalignment_deg = 0.0;   // alignment: the angle of the fitted rotation (also when rejected)
  std::size_t left_out_count = 0;  // alignment: samples not used (accelerated, or outliers of the dip)
};

// Why a fit was rejected, for a caller that forwards it (calibration over CAN answers it as its
// result code); `reason` says the same in words, with the figures and what to do.
enum class FitRejection : std::uint8_t {
  kNone = 0,
  kTooFewSamples,   // fewer held samples than the method needs
  kLowCoverage,     // too little of the orientations (sphere cells, pitch/roll spans, heading sectors)
  kHighResidual,    // the fit's rms residual above max_rms_residual_mG
  kImplausible,     // anything else: an implausible field, hard/soft iron or tilt, no convergence
};

struct FitResult {
  bool accepted = false;
  std::string reason;              // when rejected: what to do about it
  CalibrationRecord record{};      // the base record with the fitted part replaced
  FitQuality quality{};
  FitRejection rejection = FitRejection::kNone;  // when rejected: why, as a code
};

namespace calibration_fit {
inline constexpr std::size_t kMinEllipsoidSamples = 50;
inline constexpr std::size_t kMinPlanarSamples = 12;
inline constexpr std::size_t kMinLevelSamples = 100;
inline constexpr std::size_t kMinAlignmentSamples = 50;
inline constexpr std::size_t kCoverageCells = 96;  // 8 equal-area bands x 12 sectors
// Share of the kCoverageCells cells on the unit sphere hit by at least one direction.
double sphere_coverage_pct(std::span<const Eigen::Vector3d> directions);
FitResult fit(std::span<const HeldSample> samples, const CalibratorOptions& options, const CalibrationRecord& base);

// Whether a record carries a hard/soft-iron correction (an ellipsoid fit or a manual entry): what
// the alignment fit needs under it, since uncorrected iron bends the field directions with the
// attitude and the fit would take that for a rotation.
inline bool has_iron_calibration(const CalibrationRecord& record) {
  return record.method == CalibrationMethod::kEllipsoid || record.method == CalibrationMethod::kManual;
}
}  // namespace calibration_fit

class Calibrator {
 public:
  static constexpr std::size_t kCapacity = 600;

  explicit Calibrator(const CalibratorOptions& options) : options_(options) {}
  // Forgets every held sample and starts a new collection (bounded, no allocation: for a
  // calibrator made once at start-up and reused, e.g. calibration over CAN).
  void restart(const CalibratorOptions& options);
  // Offers one sample; bounded work (one pass over the held samples), no allocation.
  CollectionState add(const SensorSample& sample);
  FitResult fit(const CalibrationRecord& base) const;

  CollectionState state() const { return state_; }
  std::size_t sample_count() const { return count_; }
  double coverage_pct() const { return 100.0 * static_cast<double>(cells_.count()) / calibration_fit::kCoverageCells; }
  std::size_t non_finite_count() const { return non_finite_; }
  // Noise per axis from every good sample offered (held or not): the rms second difference
  // m[i] - 2 m[i-1] + m[i-2] over sqrt(6), which a slow tumble's motion does not reach.
  double measured_noise_mG() const;
  std::size_t faulty_count() const { return faulty_; }  // flagged faulty (other than saturated), left out
  // Flagged saturated by acquisition (a magnetometer or accelerometer count at an ADC rail), left out.
  std::size_t saturated_count() const { return saturated_; }
  std::string stop_reason() const;
  std::span<const HeldSample> samples() const { return {held_.data(), count_}; }

 private:
  void update_coverage();

  CalibratorOptions options_;
  std::array<HeldSample, kCapacity> held_{};
  std::size_t count_ = 0;
  CollectionState state_ = CollectionState::kCollecting;
  Eigen::Vector3d box_min_{0, 0, 0}, box_max_{0, 0, 0};
  std::bitset<calibration_fit::kCoverageCells> cells_;
  TimeNs last_accept_ns_ = 0;
  std::size_t non_finite_ = 0;
  std::size_t faulty_ = 0;
  std::size_t saturated_ = 0;
  Eigen::Vector3d previous_[2]{{0, 0, 0}, {0, 0, 0}};  // the last two good fields offered
  std::size_t previous_count_ = 0;
  Eigen::Vector3d second_difference_sq_{0, 0, 0};
  std::size_t second_difference_count_ = 0;
  double first_non_finite_s_ = 0.0;
};

}  // namespace strapdown
