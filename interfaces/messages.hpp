// Messages between components: plain structs, copied by value through the queues declared in
// interfaces/queues.hpp.
// Frames: body FRD (x nose, y right wing, z down), navigation NED. Units in the names.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "interfaces/clock_port.hpp"
#include "interfaces/flags.hpp"
#include "interfaces/sensor_port.hpp"

namespace strapdown {

// set_reset_sequencer -> sensor_acquisition: one magnetometer measurement in ADC counts.
struct SetResetMeasurement {
  TimeNs time_ns = 0;              // mid-point of the set and reset conversions
  Eigen::Vector3d field_counts{0, 0, 0};   // (Cset - Creset)/2 per axis: S*H, offsets cancelled
  Eigen::Vector3d offset_counts{0, 0, 0};  // (Cset + Creset)/2 per axis: this cycle's offset Vos
  Eigen::Vector3d tracked_offset_counts{0, 0, 0};  // low-passed offset
  AdcFrame set_frame{};            // raw conversions, kept for saturation checks
  AdcFrame reset_frame{};
  bool full_cycle = true;          // false: a set-only reading corrected with the tracked offset
  FlagWord flags = 0;              // kStrapFault, kAdcFault, kOffsetDrift
};

// sensor_acquisition -> attitude_heading: one validated sample in physical units.
struct SensorSample {
  TimeNs time_ns = 0;
  Eigen::Vector3d mag_G{0, 0, 0};    // magnetic field, body FRD, gauss (not yet calibrated)
  Eigen::Vector3d acc_g{0, 0, -1};   // specific force, body FRD, g (level at rest: 0, 0, -1)
  double temp_C = 20.0;
  // With a 2-axis tilt sensor the angles come directly (config attitude.tilt_sensor).
  double tilt_pitch_deg = 0.0;
  double tilt_roll_deg = 0.0;
  // Rate gyro (config gyro.present, or gyro_* columns in a recording): body FRD angular rate
  // (p, q, r), right-handed about x, y, z, deg/s, uncorrected (the AHRS estimates the bias).
  bool gyro_present = false;
  Eigen::Vector3d gyro_dps{0, 0, 0};
  FlagWord flags = 0;
};

// Where the published heading comes from (solution.csv `heading_mode`, the live line, the status
// flags ahrs / heading_free on the bus).
enum class HeadingMode : std::uint8_t {
  kNone,      // no heading may be used
  kMagnetic,  // compass only: the tilt-compensated magnetic heading (no gyro)
  kSlaved,    // AHRS: gyro heading slaved to the magnetic heading while that is trustworthy
  kFree,      // AHRS: gyro heading running free while the magnetometer is not trustworthy
};

inline const char* heading_mode_name(HeadingMode mode) {
  switch (mode) {
    case HeadingMode::kNone: return "none";
    case HeadingMode::kMagnetic: return "magnetic";
    case HeadingMode::kSlaved: return "slaved";
    case HeadingMode::kFree: return "free";
  }
  return "none";
}

// attitude_heading -> geomagnetic_monitor -> accel_monitor -> ahrs -> output_publisher -> sinks: the
// per-sample solution; each stage fills its own fields and adds its own flags (flags.hpp).
struct AttitudeSolution {
  TimeNs time_ns = 0;
  double heading_mag_deg = 0.0;    // [0, 360), clockwise from magnetic north
  double heading_true_deg = 0.0;   // [0, 360), magnetic + declination
  double declination_deg = 0.0;    // east positive
  double pitch_deg = 0.0;          // nose up +
  double roll_deg = 0.0;           // right wing down +
  double heading_rate_deg_s = 0.0; // clockwise +, least-squares slope over the configured window
  // Rate of change of the measured dip, the angle between the field and the accelerometer's
  // vertical. It is the same at every attitude while the accelerometer is a gravity reference
  // (gentle rocking in turbulence leaves it alone); it moves when the accelerometer stops
  // following the attitude -- a roll-in, whose accelerometer reads level -- or the field changes.
  double dip_rate_deg_s = 0.0;
  // Both rates are measurements only when known: a full window of samples since the start, a
  // gap in the input, a time step backward or a heading that could not be computed. Unknown is
  // never "quiet": accel_monitor treats it as turning.
  bool rates_known = false;
  Eigen::Vector3d mag_cal_G{0, 0, 0};  // calibrated field, body FRD (this sample)
  Eigen::Vector3d acc_g{0, 0, -1};     // calibrated specific force, body FRD (this sample)
  // The same two vectors low-passed (attitude.filter_tau_s): pitch, roll, heading, |a| and the
  // dip come from these, so vibration and sensor noise are averaged before the trigonometry.
  Eigen::Vector3d mag_filtered_G{0, 0, 0};
  Eigen::Vector3d acc_filtered_g{0, 0, -1};
  double field_strength_G = 0.0;   // |low-passed calibrated field|
  double dip_deg = 0.0;            // measured inclination: angle of the field below the horizon
  double model_field_G = 0.0;      // the geomagnetic model's field strength here; 0: no reference
  double temp_C = 20.0;
  bool gyro_present = false;
  Eigen::Vector3d gyro_dps{0, 0, 0};   // raw rate gyro, body FRD, deg/s (when gyro_present)
  // AHRS (components/ahrs) when a gyro is present; kMagnetic / kNone otherwise.
  HeadingMode heading_mode = HeadingMode::kNone;
  double heading_free_s = 0.0;     // time the heading has run free on the gyro alone
  Eigen::Vector3d gyro_bias_dps{0, 0, 0};  // the AHRS's estimate of the gyro bias
  FlagWord flags = 0;
  bool attitude_valid = false;     // pitch and roll may be used (compass-only: decided by accel_monitor)
  bool heading_valid = false;      // magnetic heading may be used
  bool heading_true_valid = false; // true heading may be used
};

// The compass's own heading before the compass swing's deviation correction: the tilt-compensated
// magnetic heading of attitude_heading as it would read with no swing stored. A swing measures
// this one (measuring the corrected heading would fit the residual of the residual).
struct CompassHeading {
  TimeNs time_ns = 0;
  double heading_deg = 0.0;  // [0, 360), meaningful only when computable
  bool computable = false;   // a heading could be computed (no sensor fault, no missing sample, within the pitch limit)
};

}  // namespace strapdown
