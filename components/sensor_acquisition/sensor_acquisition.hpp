// sensor_acquisition: counts to physical units (gauss, g, degC), and validation of every sample.
// Each problem (saturation, non-finite value, stuck channel, physically impossible value) sets
// its own flag; nothing passes silently.
#pragma once

#include <array>
#include <cstdint>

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

  std::array<StuckDetector, 3> mag_stuck_;
  std::array<StuckDetector, 3> acc_stuck_;
  std::array<StuckDetector, 3> gyro_stuck_;
  StuckDetector temp_stuck_;
  SensorSample last_{};              // the last sample, re-sent flagged when none arrives
  Counters counters_{};
};

}  // namespace strapdown
