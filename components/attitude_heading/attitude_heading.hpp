// attitude_heading: pitch and roll from the tilt sensor, tilt compensation (the note's eq. 2 in
// body FRD), magnetic heading with atan2 (eq. 3), heading rate, measured field strength and dip.
#pragma once

#include <cstdint>

#include <array>
#include <cmath>

#include "libraries/node_config/node_config.hpp"
#include "libraries/slope_estimator/slope_estimator.hpp"
#include "interfaces/calibration.hpp"
#include "interfaces/messages.hpp"
#include "interfaces/runnable.hpp"
#include "interfaces/queues.hpp"

namespace strapdown {

// Heading rate, deg/s: the slope of the unwrapped heading (changes taken across 0/360).
class HeadingRateEstimator {
 public:
  HeadingRateEstimator(double window_s, double max_gap_s) : slope_(window_s, max_gap_s) {}
  // Returns the rate in deg/s, or 0 while not known.
  double update(TimeNs time_ns, double heading_deg);
  void reset() {
    slope_.reset();
    have_last_ = false;
  }
  bool ready() const { return slope_.known(); }

 private:
  SlopeEstimator<1> slope_;
  bool have_last_ = false;
  double last_deg_ = 0.0;
};

// Low-pass for 3-vectors: two first-order stages of time constant tau each (critically damped,
// unity gain at DC), coefficients from each sample's own time step, so the corner is the same
// at any rate. Starts from the first sample (no settling from zero). tau = 0: passes through.
// A step longer than max_gap (or backward) restarts it from that sample: a filter never blends
// across a hole in the input.
class VectorLowPass {
 public:
  VectorLowPass(double tau_s, double max_gap_s) : tau_s_(tau_s), max_gap_ns_(from_seconds(max_gap_s)) {}
  const Eigen::Vector3d& update(TimeNs time_ns, const Eigen::Vector3d& x);
  void reset() { started_ = false; }
  const Eigen::Vector3d& value() const { return stage2_; }

 private:
  double tau_s_;
  TimeNs max_gap_ns_;
  bool started_ = false;
  TimeNs last_ns_ = 0;
  TimeNs gain_dt_ns_ = -1;  // the step gain_ was computed for (none yet): a fixed rate reuses it
  double gain_ = 0.0;
  Eigen::Vector3d stage1_{0, 0, 0};
  Eigen::Vector3d stage2_{0, 0, 0};
};

class AttitudeHeading final : public Runnable {
 public:
  // heading_tap: when a compass swing over CAN is wired, every frame's heading before the
  // deviation correction is copied there (null: not wired, nothing copied).
  AttitudeHeading(const AttitudeConfig& config, const CalibrationSource& calibration, SampleQueue& in,
                  SolutionQueue& out, CompassHeadingTapQueue* heading_tap = nullptr);
  void run(const FrameContext& frame) override;

  // One sample to one solution, without the queues (used by tests and tools).
  AttitudeSolution solve(const SensorSample& sample);
  // The same into `s`, every field written (run() builds it in its queue slot: no copy).
  void solve(const SensorSample& sample, AttitudeSolution& s);

  // The last solved sample's heading before the compass swing's deviation correction.
  const CompassHeading& uncorrected_heading() const { return uncorrected_; }

  // Telemetry (the one shape every component has).
  struct Counters {
    std::uint64_t solved = 0;         // solutions published
    std::uint64_t no_sample = 0;      // of them for a frame without a new sample (flagged no_sample)
    std::uint64_t tilt_unusable = 0;  // samples whose tilt reference could not enter the filter (fault, NaN)
  };
  const Counters& counters() const { return counters_; }

 private:
  const CalibrationSource& calibration_;
  SampleQueue& in_;
  SolutionQueue& out_;
  CompassHeadingTapQueue* heading_tap_;
  CompassHeading uncorrected_{};
  TiltSensorKind tilt_sensor_;
  double pitch_limit_deg_;
  VectorLowPass mag_filter_;
  VectorLowPass acc_filter_;
  VectorLowPass tilt_filter_;  // the tilt reference: the accelerometer, or a 2-axis sensor's angles as a vector
  HeadingRateEstimator rate_;
  SlopeEstimator<1> dip_rate_;  // d(measured dip)/dt
  bool have_dip_ = false;
  double last_dip_deg_ = 0.0;
  Counters counters_{};
};

}  // namespace strapdown
