#include "components/attitude_heading/attitude_heading.hpp"

#include <cmath>

#include "interfaces/frames.hpp"
#include "libraries/heading_math/heading_math.hpp"

namespace strapdown {

double HeadingRateEstimator::update(TimeNs time_ns, double heading_deg) {
  double unwrapped = heading_deg;
  if (count_ > 0) {
    const Entry& last = ring_[(head_ + kCapacity - 1) % kCapacity];
    unwrapped = last.unwrapped_deg + wrap_180(heading_deg - wrap_360(last.unwrapped_deg));
    if (time_ns <= last.time_ns) {
      // Time stood still or went backward (a clock fault): the history no longer measures a rate.
      count_ = 0;
      ready_ = false;
      ring_[head_] = {time_ns, heading_deg};
      head_ = (head_ + 1) % kCapacity;
      count_ = 1;
      return 0.0;
    }
  }
  ring_[head_] = {time_ns, unwrapped};
  head_ = (head_ + 1) % kCapacity;
  if (count_ < kCapacity) ++count_;
  // The newest entry at least a window old, else the oldest held.
  std::size_t back = 1;
  Entry base = ring_[(head_ + kCapacity - 1) % kCapacity];
  for (; back < count_; ++back) {
    base = ring_[(head_ + kCapacity - 1 - back) % kCapacity];
    if (time_ns - base.time_ns >= window_ns_) break;
  }
  const TimeNs span_ns = time_ns - base.time_ns;
  ready_ = span_ns * 2 >= window_ns_;
  if (!ready_) return 0.0;
  return (unwrapped - base.unwrapped_deg) / to_seconds(span_ns);
}

AttitudeHeading::AttitudeHeading(const AttitudeConfig& config, const CalibrationSource& calibration,
                                 SampleQueue& in, SolutionQueue& out)
    : calibration_(calibration),
      in_(in),
      out_(out),
      tilt_sensor_(config.tilt_sensor),
      pitch_limit_deg_(config.pitch_limit_deg),
      rate_(config.heading_rate_window_s) {}

void AttitudeHeading::run(const FrameContext& frame) {
  SensorSample sample;
  if (!in_.pop_latest(sample)) {
    sample.time_ns = frame.frame_time_ns;
    sample.flags = flag::kNoSample;
  }
  out_.push(solve(sample));
}

AttitudeSolution AttitudeHeading::solve(const SensorSample& sample) {
  const Calibration& cal = calibration_.active();
  AttitudeSolution s;
  s.time_ns = sample.time_ns;
  s.temp_C = sample.temp_C;
  s.flags = sample.flags;
  if (!cal.calibrated) s.flags |= flag::kUncalibrated;

  heading_math::Tilt tilt{};
  s.acc_g = cal.apply_acc(sample.acc_g);
  if (tilt_sensor_ == TiltSensorKind::kTwoAxis) {
    tilt = {deg_to_rad(sample.tilt_pitch_deg - cal.tilt_zero_pitch_deg),
            deg_to_rad(sample.tilt_roll_deg - cal.tilt_zero_roll_deg)};
  } else {
    tilt = heading_math::tilt_from_specific_force(s.acc_g);
  }
  s.pitch_deg = rad_to_deg(tilt.pitch_rad);
  s.roll_deg = rad_to_deg(tilt.roll_rad);
  s.attitude_valid = (s.flags & flag::kAttitudeInvalidating) == 0 && std::isfinite(s.pitch_deg) &&
                     std::isfinite(s.roll_deg);

  s.mag_cal_G = cal.apply_mag(sample.mag_G);
  s.field_strength_G = s.mag_cal_G.norm();
  // Down in the body is along -f at rest; the dip is the field's angle below the horizon.
  const Eigen::Vector3d down = tilt_sensor_ == TiltSensorKind::kTwoAxis
                                   ? Eigen::Vector3d(-std::sin(tilt.pitch_rad),
                                                     std::cos(tilt.pitch_rad) * std::sin(tilt.roll_rad),
                                                     std::cos(tilt.pitch_rad) * std::cos(tilt.roll_rad))
                                   : Eigen::Vector3d(-s.acc_g.normalized());
  s.dip_deg = s.field_strength_G > 0 ? rad_to_deg(std::asin(std::clamp(s.mag_cal_G.dot(down) / s.field_strength_G, -1.0, 1.0)))
                                     : 0.0;

  if (std::abs(s.pitch_deg) > pitch_limit_deg_) s.flags |= flag::kPitchLimit;
  const Eigen::Vector2d horizontal = heading_math::horizontal_field(s.mag_cal_G, tilt);
  const double heading = heading_math::heading_deg(horizontal);
  const bool computable = std::isfinite(heading) &&
                          (s.flags & (flag::kMagFaults | flag::kAccFaults | flag::kNoSample | flag::kPitchLimit)) == 0;
  if (computable) {
    s.heading_mag_deg = heading;
    s.heading_rate_deg_s = rate_.update(s.time_ns, heading);
  } else {
    // A heading that cannot be computed is not made up, and the rate history it would have
    // fed is dropped so an old rate cannot leak past the gap.
    s.heading_mag_deg = std::isfinite(heading) ? heading : 0.0;
    s.heading_rate_deg_s = 0.0;
    rate_.reset();
  }
  // The true heading and kNoPosition are geomagnetic_monitor's: until it adds a declination the
  // true heading equals the magnetic one.
  s.heading_true_deg = s.heading_mag_deg;
  s.heading_valid = false;        // decided by accel_monitor, which sees every gate
  s.heading_true_valid = false;
  return s;
}

}  // namespace strapdown
