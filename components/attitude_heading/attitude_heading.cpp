#include "components/attitude_heading/attitude_heading.hpp"

#include <cmath>

#include "interfaces/frames.hpp"
#include "libraries/heading_math/heading_math.hpp"

namespace strapdown {

double HeadingRateEstimator::update(TimeNs time_ns, double heading_deg) {
  // Changes are taken across 0/360 (a step of more than 180 deg between two samples would be
  // over 1800 deg/s at 10 Hz: not a heading).
  const double change = have_last_ ? wrap_180(heading_deg - last_deg_) : 0.0;
  have_last_ = true;
  last_deg_ = heading_deg;
  slope_.update(time_ns, Eigen::Matrix<double, 1, 1>(change));
  return slope_.known() ? slope_.slope_per_s()(0) : 0.0;
}

const Eigen::Vector3d& VectorLowPass::update(TimeNs time_ns, const Eigen::Vector3d& x) {
  if (!started_ || tau_s_ <= 0.0 || time_ns <= last_ns_ || time_ns - last_ns_ > max_gap_ns_) {
    started_ = true;
    stage1_ = stage2_ = x;
  } else {
    const TimeNs dt_ns = time_ns - last_ns_;
    if (dt_ns != gain_dt_ns_) {
      gain_dt_ns_ = dt_ns;
      gain_ = -std::expm1(-to_seconds(dt_ns) / tau_s_);  // 1 - e^(-dt/tau)
    }
    const double a = gain_;
    stage1_ += a * (x - stage1_);
    stage2_ += a * (stage1_ - stage2_);
  }
  last_ns_ = time_ns;
  return stage2_;
}

AttitudeHeading::AttitudeHeading(const AttitudeConfig& config, const CalibrationSource& calibration,
                                 SampleQueue& in, SolutionQueue& out, CompassHeadingTapQueue* heading_tap)
    : calibration_(calibration),
      in_(in),
      out_(out),
      heading_tap_(heading_tap),
      tilt_sensor_(config.tilt_sensor),
      pitch_limit_deg_(config.pitch_limit_deg),
      mag_filter_(config.filter_tau_s, config.max_sample_gap_s),
      acc_filter_(config.filter_tau_s, config.max_sample_gap_s),
      tilt_filter_(config.filter_tau_s, config.max_sample_gap_s),
      rate_(config.heading_rate_window_s, config.max_sample_gap_s),
      dip_rate_(config.dip_rate_window_s, config.max_sample_gap_s) {}

void AttitudeHeading::run(const FrameContext& frame) {
  // Read in place and solved in place: no copy of the sample, nor of the solution.
  AttitudeSolution& out = out_.claim();
  if (const SensorSample* sample = in_.front_latest(); sample != nullptr) {
    solve(*sample, out);
    in_.pop_front();
  } else {
    SensorSample missing;
    missing.time_ns = frame.frame_time_ns;
    missing.flags = flag::kNoSample;
    ++counters_.no_sample;
    solve(missing, out);
  }
  // The tap gets this frame's heading as it was before the deviation correction (solve() keeps it).
  if (heading_tap_ != nullptr) heading_tap_->push(uncorrected_);
  out_.commit();
  ++counters_.solved;
}

AttitudeSolution AttitudeHeading::solve(const SensorSample& sample) {
  AttitudeSolution s;
  solve(sample, s);
  return s;
}

void AttitudeHeading::solve(const SensorSample& sample, AttitudeSolution& s) {
  const Calibration& cal = calibration_.active();
  s = AttitudeSolution{};  // a queue slot holds an older solution: every field from its default
  s.time_ns = sample.time_ns;
  s.temp_C = sample.temp_C;
  s.gyro_present = sample.gyro_present;
  s.gyro_dps = sample.gyro_dps;  // raw: the AHRS estimates the bias
  s.flags = sample.flags;
  if (!cal.calibrated) s.flags |= flag::kUncalibrated;

  // Only good samples enter the filters (one NaN would poison them for good); a bad one
  // restarts them, so what comes out after a fault is made of samples from after it.
  s.acc_g = cal.apply_acc(sample.acc_g);
  const bool tilt_usable = (s.flags & (flag::kAccFaults | flag::kNoSample)) == 0;
  if (tilt_usable && s.acc_g.allFinite()) {
    s.acc_filtered_g = acc_filter_.update(s.time_ns, s.acc_g);
  } else {
    acc_filter_.reset();
    s.acc_filtered_g = s.acc_g;
    ++counters_.tilt_unusable;
  }
  // The tilt reference as a specific-force-like vector, so both kinds of tilt sensor are
  // filtered alike: the accelerometer itself, or (0,0,-1) g rotated by a 2-axis sensor's angles.
  Eigen::Vector3d tilt_vector = s.acc_filtered_g;
  if (tilt_sensor_ == TiltSensorKind::kTwoAxis) {
    const double p = deg_to_rad(sample.tilt_pitch_deg - cal.tilt_zero_pitch_deg);
    const double r = deg_to_rad(sample.tilt_roll_deg - cal.tilt_zero_roll_deg);
    tilt_vector = Eigen::Vector3d(std::sin(p), -std::cos(p) * std::sin(r), -std::cos(p) * std::cos(r));
    if (tilt_usable && tilt_vector.allFinite()) {
      tilt_vector = tilt_filter_.update(s.time_ns, tilt_vector);
    } else {
      tilt_filter_.reset();
    }
  }
  // The angles, and eq. 2's sines and cosines from the vector's ratios (no sincos of the angles).
  const heading_math::ForceTilt tilt = heading_math::tilt_and_trig_from_specific_force(tilt_vector);
  s.pitch_deg = rad_to_deg(tilt.angles.pitch_rad);
  s.roll_deg = rad_to_deg(tilt.angles.roll_rad);
  // Sensor-level validity only; in compass-only mode accel_monitor adds the gates and the hold.
  s.attitude_valid = (s.flags & flag::kAttitudeInvalidating) == 0 && std::isfinite(s.pitch_deg) &&
                     std::isfinite(s.roll_deg);

  s.mag_cal_G = cal.apply_mag(sample.mag_G);
  if ((s.flags & (flag::kMagFaults | flag::kNoSample)) == 0 && s.mag_cal_G.allFinite()) {
    s.mag_filtered_G = mag_filter_.update(s.time_ns, s.mag_cal_G);
  } else {
    mag_filter_.reset();
    s.mag_filtered_G = s.mag_cal_G;
  }
  const Eigen::Vector3d& m = s.mag_filtered_G;
  s.field_strength_G = m.norm();
  // Down in the body is along -f at rest; the dip is the field's angle below the horizon.
  const Eigen::Vector3d down = -tilt_vector.normalized();
  s.dip_deg = s.field_strength_G > 0 ? rad_to_deg(std::asin(std::clamp(m.dot(down) / s.field_strength_G, -1.0, 1.0)))
                                     : 0.0;

  if (std::abs(s.pitch_deg) > pitch_limit_deg_) s.flags |= flag::kPitchLimit;
  const Eigen::Vector2d horizontal = heading_math::horizontal_field(m, tilt.trig);
  double heading = heading_math::heading_deg(horizontal);
  // Kept before any deviation correction: a compass swing measures the compass without the swing.
  const double uncorrected_deg = heading;
  // The compass swing's residual deviation, evaluated at the indicated heading (the only one
  // known here). Without a swing the heading is not touched at all: bit-identical to no swing.
  if (cal.deviation.any() && std::isfinite(heading)) heading = cal.deviation.corrected_deg(heading);
  const bool computable = std::isfinite(heading) && s.field_strength_G > 0.0 &&
                          (s.flags & (flag::kMagFaults | flag::kAccFaults | flag::kNoSample | flag::kPitchLimit)) == 0;
  uncorrected_.time_ns = s.time_ns;
  uncorrected_.heading_deg = computable ? uncorrected_deg : 0.0;
  uncorrected_.computable = computable;
  if (computable) {
    s.heading_mag_deg = heading;
    s.heading_rate_deg_s = rate_.update(s.time_ns, heading);
    dip_rate_.update(s.time_ns, Eigen::Matrix<double, 1, 1>(have_dip_ ? s.dip_deg - last_dip_deg_ : 0.0));
    have_dip_ = true;
    last_dip_deg_ = s.dip_deg;
    s.rates_known = rate_.ready() && dip_rate_.known();
    s.dip_rate_deg_s = s.rates_known ? dip_rate_.slope_per_s()(0) : 0.0;
  } else {
    // A heading that cannot be computed is not made up, and the rate history it would have
    // fed is dropped so an old rate cannot leak past the gap: the rates are unknown until a
    // full window has come in again.
    s.heading_mag_deg = std::isfinite(heading) ? heading : 0.0;
    s.heading_rate_deg_s = 0.0;
    s.dip_rate_deg_s = 0.0;
    s.rates_known = false;
    rate_.reset();
    dip_rate_.reset();
    have_dip_ = false;
  }
  // The true heading and kNoPosition are geomagnetic_monitor's: until it adds a declination the
  // true heading equals the magnetic one.
  s.heading_true_deg = s.heading_mag_deg;
  s.heading_valid = false;        // decided by accel_monitor, which sees every gate
  s.heading_true_valid = false;
}

}  // namespace strapdown
