// The calibration table the heading computer applies, and the port it reads it through.
// field_cal = alignment * soft_iron * (field_raw - hard_iron)
// acc_cal   = acc_scale .* (acc_raw - acc_offset)        (tilt_zero for a 2-axis tilt sensor)
#pragma once

#include <Eigen/Core>

namespace strapdown {

struct Calibration {
  Eigen::Vector3d hard_iron_G = Eigen::Vector3d::Zero();      // body FRD, gauss
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Identity();    // maps the ellipsoid to a sphere
  Eigen::Matrix3d mag_to_acc = Eigen::Matrix3d::Identity();   // magnetometer axes -> tilt axes
  Eigen::Vector3d acc_offset_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_scale = Eigen::Vector3d::Ones();
  double tilt_zero_pitch_deg = 0.0;  // leveling of a 2-axis tilt sensor
  double tilt_zero_roll_deg = 0.0;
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
