// sensor_acquisition: counts to physical units (gauss, g, degC), and validation of every sample.
// Each problem (saturation, non-finite value, stuck channel, physically impossible value) sets
// its own flag; nothing passes silently.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "libraries/node_config/node_config.hpp"
#include "interfaces/messages.hpp"
#include "interfaces/physical_sample_port.hpp"
#include "interfaces/runnable.hpp"
#include "interfaces/queues.hpp"

namespace strapdown {

// Counts how often a channel repeats the same value; "stuck" once it reaches the limit.
class StuckDetector {
 public:
  explicit StuckDetector(int limit = 0) : limit_(limit) {}
  bool update(double value) {
    if (limit_ <= 0) return false;
    repeats_ = (have_last_ && value == last_) ? repeats_ + 1 : 1;
    last_ = value;
    have_last_ = true;
    return repeats_ >= limit_;
  }

 private:
  int limit_;
  int repeats_ = 0;
  double last_ = 0.0;
  bool have_last_ = false;
};

// A vector's length against a limit, decided on its squared length with the very answer of
// comparing the square root (Eigen's norm() is sqrt(squaredNorm())): sqrt is correctly rounded
// and never decreasing, so "sqrt(x) > limit" holds exactly from some x on, and "sqrt(x) >= limit"
// from another; both are found once, here, so the per-sample range checks wait on no square
// root. A limit that is not finite and >= 0 is compared through sqrt, as before.
class NormLimit {
 public:
  explicit NormLimit(double limit) : limit_(limit) {
    exact_ = std::isfinite(limit) && limit >= 0.0 && std::isfinite(4.0 * limit * limit);
    if (!exact_) return;
    above_from_ = first_square([limit](double x) { return std::sqrt(x) > limit; });
    at_least_from_ = first_square([limit](double x) { return std::sqrt(x) >= limit; });
  }
  // sqrt(squared_norm) > limit, and sqrt(squared_norm) < limit (NaN: false, as the comparison).
  bool above(double squared_norm) const {
    return exact_ ? squared_norm >= above_from_ : std::sqrt(squared_norm) > limit_;
  }
  bool below(double squared_norm) const {
    return exact_ ? squared_norm < at_least_from_ : std::sqrt(squared_norm) < limit_;
  }

 private:
  // The smallest x >= 0 for which `holds` (true from some x on) is true; a few steps from limit^2.
  template <typename Holds>
  double first_square(Holds holds) const {
    double x = limit_ * limit_;
    while (x > 0.0 && holds(std::nextafter(x, 0.0))) x = std::nextafter(x, 0.0);
    while (!holds(x)) x = std::nextafter(x, std::numeric_limits<double>::infinity());
    return x;
  }
  double limit_;
  bool exact_ = false;
  double above_from_ = 0.0;
  double at_least_from_ = 0.0;
};

class SensorAcquisition final : public Runnable {
 public:
  // Exactly one input is used: raw measurements from the sequencer (the hardware chain), or
  // physical samples from a recording (set/reset already applied by whoever recorded them).
  // raw_tap: when a calibration collector is wired, every sample is copied there too.
  // Its config: [mag], [acc], [temp], [attitude] for the kind of tilt sensor, [gyro] (none fitted
  // by default).
  SensorAcquisition(const MagConfig& mag, const AccConfig& acc, const TempConfig& temp,
                    const AttitudeConfig& attitude, MeasurementQueue* raw_in,
                    PhysicalSamplePort* physical_in, SampleQueue& out, RawSampleTapQueue* raw_tap = nullptr,
                    const GyroConfig& gyro = GyroConfig{});

  void run(const FrameContext& frame) override;

  // Unit conversions, exposed for tests and the error budget tool.
  Eigen::Vector3d field_G(const Eigen::Vector3d& field_counts, double temp_C) const;
  Eigen::Vector3d acc_g(const AdcFrame& frame) const;
  double temp_C(std::int32_t counts) const;
  Eigen::Vector3d gyro_dps(const AdcFrame& frame) const;

  struct Counters {
    std::uint32_t missed_sample_count = 0;  // frames with no new sample (re-sent flagged no_sample)
  };
  const Counters& counters() const { return counters_; }

 private:
  SensorSample from_counts(const SetResetMeasurement& m);
  void validate_physical(SensorSample& sample);
  // The gyro checks shared by both inputs: stuck (every axis repeating), range.
  void check_gyro(SensorSample& sample, const std::array<double, 3>& stuck_values);

  MeasurementQueue* raw_in_;
  PhysicalSamplePort* physical_in_;
  SampleQueue& out_;
  RawSampleTapQueue* raw_tap_;

  MagConfig mag_;
  AccConfig acc_;
  TempConfig temp_;
  GyroConfig gyro_;
  TiltSensorKind tilt_sensor_;
  double counts_per_G_;
  double g_per_count_;
  std::int32_t mag_max_count_, mag_min_count_;
  std::int32_t acc_max_count_, acc_min_count_;
  double dps_per_count_;
  std::int32_t gyro_max_count_, gyro_min_count_;

  NormLimit mag_max_, mag_min_, acc_max_;
  std::array<StuckDetector, 3> mag_stuck_;
  std::array<StuckDetector, 3> acc_stuck_;
  std::array<StuckDetector, 3> gyro_stuck_;
  StuckDetector temp_stuck_;
  SensorSample last_{};              // the last sample, re-sent flagged when none arrives
  Counters counters_{};
};

}  // namespace strapdown
