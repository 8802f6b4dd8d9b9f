#include "components/sensor_acquisition/sensor_acquisition.hpp"

#include <algorithm>
#include <cmath>

namespace strapdown {
namespace {
bool all_of(const std::array<bool, 3>& b) { return b[0] && b[1] && b[2]; }

bool near_rail(std::int32_t counts, std::int32_t min_count, std::int32_t max_count, int margin) {
  return counts >= max_count - margin || counts <= min_count + margin;
}
}  // namespace

SensorAcquisition::SensorAcquisition(const MagConfig& mag, const AccConfig& acc, const TempConfig& temp,
                                     const AttitudeConfig& attitude, MeasurementQueue* raw_in,
                                     PhysicalSamplePort* physical_in, SampleQueue& out,
                                     RawSampleTapQueue* raw_tap, const GyroConfig& gyro)
    : raw_in_(raw_in),
      physical_in_(physical_in),
      out_(out),
      raw_tap_(raw_tap),
      mag_(mag),
      acc_(acc),
      temp_(temp),
      gyro_(gyro),
      tilt_sensor_(attitude.tilt_sensor),
      counts_per_G_(mag_counts_per_gauss(mag)),
      g_per_count_(acc_g_per_count(acc)),
      mag_max_count_(static_cast<std::int32_t>((1LL << (mag.adc_bits - 1)) - 1)),
      mag_min_count_(static_cast<std::int32_t>(-(1LL << (mag.adc_bits - 1)))),
      acc_max_count_(static_cast<std::int32_t>((1LL << (acc.adc_bits - 1)) - 1)),
      acc_min_count_(static_cast<std::int32_t>(-(1LL << (acc.adc_bits - 1)))),
      dps_per_count_(gyro_dps_per_count(gyro)),
      gyro_max_count_(static_cast<std::int32_t>((1LL << (gyro.adc_bits - 1)) - 1)),
      gyro_min_count_(static_cast<std::int32_t>(-(1LL << (gyro.adc_bits - 1)))),
      mag_max_(mag.max_field_G),
      mag_min_(mag.min_field_G),
      acc_max_(acc.max_g),
      mag_stuck_{StuckDetector(mag.stuck_count), StuckDetector(mag.stuck_count),
                 StuckDetector(mag.stuck_count)},
      acc_stuck_{StuckDetector(acc.stuck_count), StuckDetector(acc.stuck_count),
                 StuckDetector(acc.stuck_count)},
      gyro_stuck_{StuckDetector(gyro.stuck_count), StuckDetector(gyro.stuck_count),
                  StuckDetector(gyro.stuck_count)},
      temp_stuck_(temp.stuck_count) {}

Eigen::Vector3d SensorAcquisition::field_G(const Eigen::Vector3d& field_counts, double temp_C) const {
  const double sensitivity_scale = 1.0 + mag_.sensitivity_tempco_per_C * (temp_C - mag_.reference_temp_C);
  return field_counts / (counts_per_G_ * sensitivity_scale);
}

Eigen::Vector3d SensorAcquisition::acc_g(const AdcFrame& frame) const {
  return {frame.acc_counts[0] * g_per_count_, frame.acc_counts[1] * g_per_count_,
          frame.acc_counts[2] * g_per_count_};
}

Eigen::Vector3d SensorAcquisition::gyro_dps(const AdcFrame& frame) const {
  return {frame.gyro_counts[0] * dps_per_count_, frame.gyro_counts[1] * dps_per_count_,
          frame.gyro_counts[2] * dps_per_count_};
}

void SensorAcquisition::check_gyro(SensorSample& s, const std::array<double, 3>& stuck_values) {
  std::array<bool, 3> repeating{};
  for (std::size_t axis = 0; axis < 3; ++axis) repeating[axis] = gyro_stuck_[axis].update(stuck_values[axis]);
  if (all_of(repeating)) s.flags |= flag::kGyroStuck;
  // A NaN compares false: the range check cannot clear a not-finite flag, nor raise a second one.
  if (s.gyro_dps.allFinite() && s.gyro_dps.cwiseAbs().maxCoeff() > gyro_.max_dps) s.flags |= flag::kGyroOutOfRange;
}

double SensorAcquisition::temp_C(std::int32_t counts) const {
  return counts * temp_.C_per_count + temp_.offset_C;
}

void SensorAcquisition::run(const FrameContext& frame) {
  // Built in its queue slot (no copy into the queue).
  SensorSample& sample = out_.claim();
  bool have = false;
  if (raw_in_ != nullptr) {
    SetResetMeasurement m;
    if (raw_in_->pop_latest(m)) {
      sample = from_counts(m);
      have = true;
    }
  } else if (physical_in_ != nullptr) {
    // The slot holds an older sample: every field from its default, as a fresh sample had, so a
    // port that leaves a field alone cannot pass an old value on.
    sample = SensorSample{};
    if (physical_in_->read(sample)) {
      validate_physical(sample);
      have = true;
    }
  }
  if (!have) {
    // Never let the previous values pass as new: re-send them flagged as missing.
    ++counters_.missed_sample_count;
    sample = last_;
    sample.time_ns = frame.frame_time_ns;
    sample.flags |= flag::kNoSample;
  } else {
    last_ = sample;
  }
  out_.commit();
  if (raw_tap_ != nullptr) raw_tap_->push(sample);
}

SensorSample SensorAcquisition::from_counts(const SetResetMeasurement& m) {
  SensorSample s;
  s.time_ns = m.time_ns;
  s.flags = m.flags;
  if (m.flags & (flag::kStrapFault | flag::kAdcFault)) {
    // The conversion did not complete: there is no field to convert.
    s.mag_G = last_.mag_G;
    s.acc_g = last_.acc_g;
    s.temp_C = last_.temp_C;
    s.gyro_present = gyro_.present;
    s.gyro_dps = last_.gyro_dps;
    if (m.flags & flag::kAdcFault) {
      s.flags |= flag::kTempInvalid;  // kAdcFault voids tilt too
      if (gyro_.present) s.flags |= flag::kGyroNotFinite;  // and the rate: there is no conversion
    }
    return s;
  }
  const AdcFrame& a = m.set_frame;
  const AdcFrame& b = m.reset_frame;
  s.temp_C = 0.5 * (temp_C(a.temp_counts) + temp_C(b.temp_counts));
  s.mag_G = field_G(m.field_counts, s.temp_C);
  const Eigen::Vector3d acc_a = acc_g(a);
  const Eigen::Vector3d acc_b = acc_g(b);
  s.acc_g = 0.5 * (acc_a + acc_b);
  if (tilt_sensor_ == TiltSensorKind::kTwoAxis) {
    s.tilt_pitch_deg = 0.5 * (a.acc_counts[0] + b.acc_counts[0]) * acc_.tilt_deg_per_count;
    s.tilt_roll_deg = 0.5 * (a.acc_counts[1] + b.acc_counts[1]) * acc_.tilt_deg_per_count;
  }
  // Stuck is judged on the raw conversions, and only when every axis repeats: one quiet axis of a
  // unit at rest may hold a count for a while, a dead ADC or bus holds them all.
  std::array<bool, 3> mag_repeating{}, acc_repeating{};
  for (int axis = 0; axis < 3; ++axis) {
    if (near_rail(a.mag_counts[axis], mag_min_count_, mag_max_count_, mag_.saturation_margin_counts) ||
        near_rail(b.mag_counts[axis], mag_min_count_, mag_max_count_, mag_.saturation_margin_counts)) {
      s.flags |= flag::kMagSaturated;
    }
    const bool acc_axis_used = tilt_sensor_ == TiltSensorKind::kAccelerometer || axis < 2;
    if (acc_axis_used &&
        (near_rail(a.acc_counts[axis], acc_min_count_, acc_max_count_, acc_.saturation_margin_counts) ||
         near_rail(b.acc_counts[axis], acc_min_count_, acc_max_count_, acc_.saturation_margin_counts))) {
      s.flags |= flag::kAccSaturated;
    }
    mag_repeating[axis] = mag_stuck_[axis].update(a.mag_counts[axis]);
    acc_repeating[axis] = acc_axis_used && acc_stuck_[axis].update(a.acc_counts[axis]);
  }
  if (all_of(mag_repeating)) s.flags |= flag::kMagStuck;
  const std::size_t acc_axes = tilt_sensor_ == TiltSensorKind::kAccelerometer ? 3 : 2;
  if (std::all_of(acc_repeating.begin(), acc_repeating.begin() + static_cast<std::ptrdiff_t>(acc_axes), [](bool b) { return b; })) {
    s.flags |= flag::kAccStuck;
  }
  if (temp_stuck_.update(a.temp_counts)) s.flags |= flag::kTempInvalid;
  const double field_sq = s.mag_G.squaredNorm();
  if (mag_max_.above(field_sq) || mag_min_.below(field_sq)) s.flags |= flag::kMagOutOfRange;
  if (tilt_sensor_ == TiltSensorKind::kAccelerometer && acc_max_.above(s.acc_g.squaredNorm())) {
    s.flags |= flag::kAccOutOfRange;
  }
  if (s.temp_C < temp_.min_C || s.temp_C > temp_.max_C) s.flags |= flag::kTempInvalid;
  if (gyro_.present) {
    s.gyro_present = true;
    s.gyro_dps = 0.5 * (gyro_dps(a) + gyro_dps(b));
    for (std::size_t axis = 0; axis < 3; ++axis) {
      if (near_rail(a.gyro_counts[axis], gyro_min_count_, gyro_max_count_, gyro_.saturation_margin_counts) ||
          near_rail(b.gyro_counts[axis], gyro_min_count_, gyro_max_count_, gyro_.saturation_margin_counts)) {
        s.flags |= flag::kGyroSaturated;
      }
    }
    check_gyro(s, {static_cast<double>(a.gyro_counts[0]), static_cast<double>(a.gyro_counts[1]),
                   static_cast<double>(a.gyro_counts[2])});
  }
  return s;
}

void SensorAcquisition::validate_physical(SensorSample& s) {
  if (!s.mag_G.allFinite()) s.flags |= flag::kMagNotFinite;
  const bool tilt_direct = tilt_sensor_ == TiltSensorKind::kTwoAxis;
  if (tilt_direct ? !(std::isfinite(s.tilt_pitch_deg) && std::isfinite(s.tilt_roll_deg))
                  : !s.acc_g.allFinite()) {
    s.flags |= flag::kAccNotFinite;
  }
  if (!std::isfinite(s.temp_C) || s.temp_C < temp_.min_C || s.temp_C > temp_.max_C) {
    s.flags |= flag::kTempInvalid;
  }
  std::array<bool, 3> mag_repeating{}, acc_repeating{};
  for (int axis = 0; axis < 3; ++axis) {
    mag_repeating[axis] = mag_stuck_[axis].update(s.mag_G[axis]);
    if (!tilt_direct) acc_repeating[axis] = acc_stuck_[axis].update(s.acc_g[axis]);
  }
  if (all_of(mag_repeating)) s.flags |= flag::kMagStuck;
  if (!tilt_direct && all_of(acc_repeating)) s.flags |= flag::kAccStuck;
  if (tilt_direct) {
    const bool pitch_repeating = acc_stuck_[0].update(s.tilt_pitch_deg);
    if (acc_stuck_[1].update(s.tilt_roll_deg) && pitch_repeating) s.flags |= flag::kAccStuck;
    if (std::abs(s.tilt_pitch_deg) > 90.0 || std::abs(s.tilt_roll_deg) > 180.0) s.flags |= flag::kAccOutOfRange;
  }
  // A NaN compares false, so the range checks below cannot clear what the checks above found.
  if (s.mag_G.allFinite()) {
    const double field_sq = s.mag_G.squaredNorm();
    if (mag_max_.above(field_sq) || mag_min_.below(field_sq)) s.flags |= flag::kMagOutOfRange;
  }
  if (!tilt_direct && s.acc_g.allFinite() && acc_max_.above(s.acc_g.squaredNorm())) s.flags |= flag::kAccOutOfRange;
  // A recording with gyro columns carries a gyro whatever the config says; one without has none.
  if (s.gyro_present) {
    if (!s.gyro_dps.allFinite()) s.flags |= flag::kGyroNotFinite;
    check_gyro(s, {s.gyro_dps[0], s.gyro_dps[1], s.gyro_dps[2]});
  }
}

}  // namespace strapdown
