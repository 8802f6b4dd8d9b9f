// The simulated sensor head: turns a trajectory into ADC counts so the whole chain (strap,
// set/reset, acquisition) runs as it would on hardware.
//
// Magnetometer, per axis:  V_adc = gain * (strap * S(T) * (B + e) + Vos_bridge(T) + Vos_amp)
//   B  = soft_iron * C_bn * B_ned + hard_iron + extra field (a ferrous object, a wire)
//   e  = noise + linearity + hysteresis + repeatability (the note's Table 1 terms)
//   strap = +1 after a SET pulse, -1 after a RESET pulse; S(T) has a matched tempco plus a small
//   per-axis mismatch; Vos drifts with temperature (uncorrelated between axes).
// Accelerometer: f_body + offset + noise + engine vibration. Temperature: a ramp.
// Rate gyro (gyro.present), per conversion:
//   w = M * (1 + k) * w_true + b0 + b_T * (T - T_ref) + noise + engine vibration
//   w_true from the trajectory's attitude (body rates of C_bn(t)); M = I + misalignment (small
//   off-diagonal angles), k = scale-factor error per axis, b0 the turn-on bias, b_T its drift with
//   temperature, noise = density * sqrt(rate / 2) rms (white, the sampled band).
// Engine vibration: two lines (rpm / 60, the shaft, and blades * rpm / 60, the blade pass: 40 and
// 80 Hz for two blades at 2400 rpm), peak on body z and half of it on x and y, in the specific
// force and in the rate, evaluated at the conversion instant -- no anti-alias filter, so they
// alias as on hardware.
#pragma once

#include <array>
#include <random>

#include "libraries/node_config/node_config.hpp"
#include "interfaces/clock_port.hpp"
#include "interfaces/sensor_port.hpp"
#include "platform/sim/trajectory.hpp"

namespace strapdown::sim {

struct SensorFaults {
  bool strap_fails = false;      // pulse_strap returns false
  bool adc_fails = false;        // read_adc returns false
  bool stuck = false;            // every channel repeats its last conversion
  bool saturate_mag = false;     // the magnetometer x channel pinned at the positive rail
  double offset_drift_mV_per_s = 0.0;  // bridge offset walking away from now on (a failing bridge)
  Eigen::Vector3d extra_field_G{0, 0, 0};  // an added disturbance in body axes
};

class SimSensorPort final : public SensorPort {
 public:
  SimSensorPort(const NodeConfig& config, const Trajectory& trajectory, ClockPort& clock);

  bool pulse_strap(StrapPulse pulse) override;
  bool read_adc(AdcFrame& out) override;

  SensorFaults& faults() { return faults_; }
  // The true field at the sensor (after hard and soft iron), body FRD, gauss.
  Eigen::Vector3d installed_field_G(const VehicleState& state) const;
  double temperature_C(double t_s) const;
  const Eigen::Vector3d& field_ned_G() const { return field_ned_G_; }

 private:
  double axis_error_G(int axis, double field_G);
  Eigen::Vector3d vibration(double t_s, double amplitude) const;
  Eigen::Vector3d gyro_reading_dps(double t_s, double temp_C);

  const Trajectory& trajectory_;
  ClockPort& clock_;
  SimConfig sim_;
  TiltSensorKind tilt_sensor_;
  double bridge_V_per_G_;        // at the reference temperature
  double amp_gain_;
  double mag_V_per_count_;
  std::int32_t mag_max_count_;
  double acc_g_per_count_;
  std::int32_t acc_max_count_;
  double tilt_deg_per_count_;
  double temp_C_per_count_;
  double temp_offset_C_;
  double reference_temp_C_;
  Eigen::Vector3d field_ned_G_;
  Eigen::Matrix3d soft_iron_;
  Eigen::Vector3d hard_iron_G_;
  std::array<double, 3> offset_sign_{1.0, -1.0, 0.5};    // offsets drift apart, not together
  std::array<double, 3> mismatch_sign_{1.0, -1.0, 0.0};
  std::array<double, 3> linearity_sign_{1.0, -1.0, 1.0};

  SensorFaults faults_{};
  double strap_sign_ = 1.0;
  std::array<double, 3> repeatability_G_{0, 0, 0};  // redrawn at every strap pulse
  std::array<double, 3> last_field_G_{0, 0, 0};
  std::array<double, 3> hysteresis_state_{0, 0, 0};  // +1 rising, -1 falling
  double drift_mV_ = 0.0;          // accumulated offset_drift_mV_per_s
  double last_read_s_ = 0.0;
  AdcFrame last_frame_{};
  bool have_last_frame_ = false;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  // The gyro has its own noise stream: the same flight with and without a gyro has the same
  // magnetometer and accelerometer noise (AHRS and compass-only compared on identical data).
  bool gyro_present_;
  double gyro_dps_per_count_;
  std::int32_t gyro_max_count_;
  Eigen::Matrix3d gyro_misalignment_;
  Eigen::Vector3d gyro_bias_dps_;
  double gyro_noise_dps_;           // per conversion, rms
  double vibration_Hz_;             // the shaft line; the blade-pass line is vibration_blades_ times it
  double vibration_blades_;
  std::mt19937_64 gyro_rng_;
};

}  // namespace strapdown::sim
