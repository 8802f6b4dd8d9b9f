// The calibration table the heading computer applies, and the port it reads it through.
// field_cal = alignment * soft_iron * (field_raw - hard_iron)
// acc_cal   = acc_scale .* (acc_raw - acc_offset)        (tilt_zero for a 2-axis tilt sensor)
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "interfaces/frames.hpp"

namespace strapdown {

// The residual deviation left after the iron calibration, measured by a compass swing
// (`strapdown swing`): the classical coefficients of
//   delta(psi) = A + B sin(psi) + C cos(psi) + D sin(2 psi) + E cos(2 psi),   degrees,
// where delta is the error of the indicated magnetic heading psi (indicated - magnetic: positive
// when the compass reads high) and psi is the indicated heading, the only one the node knows.
// The heading computer publishes psi - delta(psi). All zero: no correction at all (the heading
// is not even touched, so it is bit-identical to a node without a swing).
struct DeviationCoefficients {
  double a_deg = 0.0;  // constant: a misaligned mounting (lubber line)
  double b_deg = 0.0;  // sin(psi): fore-and-aft hard iron
  double c_deg = 0.0;  // cos(psi): athwartships hard iron
  double d_deg = 0.0;  // sin(2 psi): soft iron, unequal fore-and-aft / athwartships
  double e_deg = 0.0;  // cos(2 psi): soft iron, cross-coupled (symmetric off-diagonal)

  bool any() const { return a_deg != 0.0 || b_deg != 0.0 || c_deg != 0.0 || d_deg != 0.0 || e_deg != 0.0; }
  bool all_finite() const {
    return std::isfinite(a_deg) && std::isfinite(b_deg) && std::isfinite(c_deg) && std::isfinite(d_deg) && std::isfinite(e_deg);
  }
  // delta at an indicated heading, degrees (no allocation, a handful of sines).
  double at_deg(double heading_deg) const {
    const double psi = deg_to_rad(heading_deg);
    return a_deg + b_deg * std::sin(psi) + c_deg * std::cos(psi) + d_deg * std::sin(2.0 * psi) + e_deg * std::cos(2.0 * psi);
  }
  // The corrected heading in [0, 360): psi - delta(psi).
  double corrected_deg(double heading_deg) const { return wrap_360(heading_deg - at_deg(heading_deg)); }
};

struct Calibration {
  Eigen::Vector3d hard_iron_G = Eigen::Vector3d::Zero();      // body FRD, gauss
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Identity();    // maps the ellipsoid to a sphere
  Eigen::Matrix3d mag_to_acc = Eigen::Matrix3d::Identity();   // magnetometer axes -> tilt axes
  Eigen::Vector3d acc_offset_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_scale = Eigen::Vector3d::Ones();
  double tilt_zero_pitch_deg = 0.0;  // leveling of a 2-axis tilt sensor
  double tilt_zero_roll_deg = 0.0;
  DeviationCoefficients deviation{};  // from a compass swing; zero: none
  bool calibrated = false;           // false: identity table, the node reports "uncalibrated"

  Eigen::Vector3d apply_mag(const Eigen::Vector3d& field_G) const {
    return mag_to_acc * (soft_iron * (field_G - hard_iron_G));
  }
  Eigen::Vector3d apply_acc(const Eigen::Vector3d& acc_g) const {
    return acc_scale.cwiseProduct(acc_g - acc_offset_g);
  }
};

// Read once per frame by the heading computer; the store behind it swaps tables only between
// frames, so a frame never sees half of an old and half of a new calibration.
class CalibrationSource {
 public:
  virtual ~CalibrationSource() = default;
  virtual const Calibration& active() const = 0;
};

// The default image: no correction, reported as uncalibrated.
class IdentityCalibration final : public CalibrationSource {
 public:
  const Calibration& active() const override { return table_; }

 private:
  Calibration table_{};
};

}  // namespace strapdown
