#include "platform/sim/sim_sensor_port.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "interfaces/frames.hpp"

namespace strapdown::sim {
namespace {
std::int32_t to_counts(double value, double per_count, std::int32_t max_count) {
  const double counts = std::round(value / per_count);
  return static_cast<std::int32_t>(std::clamp(counts, -static_cast<double>(max_count) - 1.0,
                                              static_cast<double>(max_count)));
}
}  // namespace

SimSensorPort::SimSensorPort(const NodeConfig& config, const Trajectory& trajectory, ClockPort& clock)
    : trajectory_(trajectory),
      clock_(clock),
      sim_(config.sim),
      tilt_sensor_(config.attitude.tilt_sensor),
      bridge_V_per_G_(config.mag.sensitivity_mV_per_V_per_G * 1e-3 * config.mag.bridge_supply_V),
      amp_gain_(config.mag.amp_gain),
      mag_V_per_count_(mag_volts_per_count(config.mag)),
      mag_max_count_(static_cast<std::int32_t>((1LL << (config.mag.adc_bits - 1)) - 1)),
      acc_g_per_count_(acc_g_per_count(config.acc)),
      acc_max_count_(static_cast<std::int32_t>((1LL << (config.acc.adc_bits - 1)) - 1)),
      tilt_deg_per_count_(config.acc.tilt_deg_per_count),
      temp_C_per_count_(config.temp.C_per_count),
      temp_offset_C_(config.temp.offset_C),
      reference_temp_C_(config.mag.reference_temp_C),
      field_ned_G_(field_ned(config.sim.field_total_G, config.sim.dip_deg, config.sim.declination_deg)),
      hard_iron_G_(config.sim.hard_iron_G[0], config.sim.hard_iron_G[1], config.sim.hard_iron_G[2]),
      rng_(config.sim.seed),
      gyro_present_(config.gyro.present),
      gyro_dps_per_count_(gyro_dps_per_count(config.gyro)),
      gyro_max_count_(static_cast<std::int32_t>((1LL << (config.gyro.adc_bits - 1)) - 1)),
      gyro_bias_dps_(config.sim.gyro_bias_dps[0], config.sim.gyro_bias_dps[1], config.sim.gyro_bias_dps[2]),
      gyro_noise_dps_(config.sim.gyro_noise_dps_rt_Hz * std::sqrt(config.frame.rate_Hz / 2.0)),
      vibration_Hz_(config.sim.vibration_rpm / 60.0),
      vibration_blades_(config.sim.vibration_blades),
      gyro_rng_(config.sim.seed + 0x9E3779B9u) {
  const double m = deg_to_rad(config.sim.gyro_misalignment_deg);
  const double k = config.sim.gyro_scale_error;
  gyro_misalignment_ << 1.0 + k, m, -m, -m, 1.0 - k, m, m, -m, 1.0 + k;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) soft_iron_(r, c) = config.sim.soft_iron[static_cast<std::size_t>(3 * r + c)];
}

Eigen::Vector3d SimSensorPort::vibration(double t_s, double amplitude) const {
  if (amplitude == 0.0) return Eigen::Vector3d::Zero();
  // The shaft line (rpm / 60: imbalance, 0.6 of the peak) and the blade-pass line (blades x
  // rpm / 60, 0.4), mostly along the engine mount's vertical (body z), half of it fore-aft and
  // lateral, each axis at its own phase.
  constexpr std::array<double, 3> kShare{0.5, 0.5, 1.0};
  constexpr std::array<double, 3> kPhase{0.3, 1.9, 4.1};
  const double w = 2.0 * std::numbers::pi * vibration_Hz_ * t_s;
  const double blades = static_cast<double>(vibration_blades_);
  Eigen::Vector3d out;
  for (std::size_t a = 0; a < 3; ++a) {
    out[static_cast<int>(a)] = amplitude * kShare[a] *
        (0.6 * std::sin(w + kPhase[a]) + 0.4 * std::sin(blades * (w + kPhase[a]) + 1.0));
  }
  return out;
}

Eigen::Vector3d SimSensorPort::gyro_reading_dps(double t_s, double temp_C) {
  const Eigen::Vector3d true_dps = trajectory_.body_rate_dps(t_s);
  static const std::array<double, 3> kTempcoSign{1.0, -1.0, 1.0};
  Eigen::Vector3d w = gyro_misalignment_ * true_dps + gyro_bias_dps_ + vibration(t_s, sim_.vibration_dps);
  for (int axis = 0; axis < 3; ++axis) {
    w[axis] += kTempcoSign[static_cast<std::size_t>(axis)] * sim_.gyro_bias_tempco_dps_per_C * (temp_C - reference_temp_C_) +
               gyro_noise_dps_ * normal_(gyro_rng_);
  }
  return w;
}

double SimSensorPort::temperature_C(double t_s) const { return sim_.temp_start_C + sim_.temp_rate_C_per_s * t_s; }

Eigen::Vector3d SimSensorPort::installed_field_G(const VehicleState& state) const {
  const Eigen::Matrix3d c_bn = body_from_ned(deg_to_rad(state.heading_deg), deg_to_rad(state.pitch_deg),
                                             deg_to_rad(state.roll_deg));
  return soft_iron_ * (c_bn * field_ned_G_) + hard_iron_G_ + faults_.extra_field_G;
}

bool SimSensorPort::pulse_strap(StrapPulse pulse) {
  if (faults_.strap_fails) return false;
  strap_sign_ = pulse == StrapPulse::kSet ? 1.0 : -1.0;
  // Each pulse re-aligns the magnetic domains a little differently: the repeatability term.
  for (double& r : repeatability_G_) r = sim_.mag_repeatability_fs * sim_.mag_full_scale_G * normal_(rng_);
  return true;
}

// The sensor-intrinsic errors that set/reset does not cancel (Table 1).
double SimSensorPort::axis_error_G(int axis, double field_G) {
  const double fs = sim_.mag_full_scale_G;
  const std::size_t a = static_cast<std::size_t>(axis);
  // Linearity: a deviation from the straight line of at most linearity * FS, shaped differently
  // on each axis (a shape common to all axes would act as a gain and cancel in the heading ratio).
  const double u = std::clamp(field_G / fs, -1.0, 1.0);
  const double linearity = linearity_sign_[a] * sim_.mag_linearity_fs * fs * std::sin(std::numbers::pi * u);
  // Hysteresis: the reading lags by a fixed amount on the side the field came from.
  const double change = field_G - last_field_G_[a];
  if (std::abs(change) > 1e-12) hysteresis_state_[a] = change > 0 ? 1.0 : -1.0;
  last_field_G_[a] = field_G;
  const double hysteresis = -hysteresis_state_[a] * sim_.mag_hysteresis_fs * fs;
  return sim_.mag_noise_G * normal_(rng_) + linearity + hysteresis + repeatability_G_[a];
}

bool SimSensorPort::read_adc(AdcFrame& out) {
  if (faults_.adc_fails) return false;
  if (faults_.stuck && have_last_frame_) {
    out = last_frame_;
    return true;
  }
  const double t_s = to_seconds(clock_.now_ns());
  const VehicleState state = trajectory_.at(t_s);
  const Eigen::Vector3d field = installed_field_G(state);
  const double temp_C = temperature_C(t_s);
  const double dT = temp_C - reference_temp_C_;
  drift_mV_ += faults_.offset_drift_mV_per_s * std::max(0.0, t_s - last_read_s_);
  last_read_s_ = t_s;
  for (int axis = 0; axis < 3; ++axis) {
    const std::size_t a = static_cast<std::size_t>(axis);
    const double sensitivity = bridge_V_per_G_ * (1.0 + sim_.sensitivity_tempco_per_C * dT) *
                               (1.0 + mismatch_sign_[a] * sim_.sensitivity_mismatch_per_C * dT);
    const double bridge_offset_V = 1e-3 * (sim_.bridge_offset_mV + offset_sign_[a] * sim_.bridge_offset_tempco_mV_per_C * dT +
                                           offset_sign_[a] * drift_mV_);
    const double bridge_V = strap_sign_ * sensitivity * (field[axis] + axis_error_G(axis, field[axis])) + bridge_offset_V;
    const double adc_V = amp_gain_ * (bridge_V + 1e-3 * sim_.amp_offset_mV);
    out.mag_counts[a] = to_counts(adc_V, mag_V_per_count_, mag_max_count_);
  }
  if (faults_.saturate_mag) out.mag_counts[0] = mag_max_count_;
  if (tilt_sensor_ == TiltSensorKind::kTwoAxis) {
    out.acc_counts[0] = to_counts(state.pitch_deg + sim_.acc_offset_g, tilt_deg_per_count_, 1 << 20);
    out.acc_counts[1] = to_counts(state.roll_deg + sim_.acc_offset_g, tilt_deg_per_count_, 1 << 20);
    out.acc_counts[2] = 0;
  } else {
    const Eigen::Vector3d shake_g = vibration(t_s, sim_.vibration_g);
    for (int axis = 0; axis < 3; ++axis) {
      const double f = state.specific_force_body_g[axis] + shake_g[axis] + sim_.acc_offset_g + sim_.acc_noise_g * normal_(rng_);
      out.acc_counts[static_cast<std::size_t>(axis)] = to_counts(f, acc_g_per_count_, acc_max_count_);
    }
  }
  if (gyro_present_) {
    const Eigen::Vector3d w = gyro_reading_dps(t_s, temp_C);
    for (std::size_t axis = 0; axis < 3; ++axis) {
      out.gyro_counts[axis] = to_counts(w[static_cast<int>(axis)], gyro_dps_per_count_, gyro_max_count_);
    }
  }
  out.temp_counts = static_cast<std::int32_t>(std::lround((temp_C - temp_offset_C_) / temp_C_per_count_));
  last_frame_ = out;
  have_last_frame_ = true;
  return true;
}

}  // namespace strapdown::sim
