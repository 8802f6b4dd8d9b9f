// attitude_heading: pitch and roll from the tilt sensor, tilt compensation (the note's eq. 2 in
// body FRD), magnetic heading with atan2 (eq. 3), heading rate, measured field strength and dip.
#pragma once

#include <cstdint>

#include <array>
#include <cmath>

#include "libraries/node_config/node_config.hpp"
#include "interfaces/calibration.hpp"
#include "interfaces/messages.hpp"
#include "interfaces/runnable.hpp"
#include "interfaces/queues.hpp"

namespace strapdown {

// Least-squares slope against time of N channels at once, exponentially weighted (time constant
// tau = window / 2, so the estimate lags a ramp by window / 2 like a plain window would), in O(1)
// work per sample and no history buffer: five running sums, at any sample rate and with jitter.
// The sums are kept in coordinates centred on the newest sample (time relative to it, values as
// changes from it), shifted at each update, so nothing grows with time or with the heading's
// turns and no large nearly equal numbers are subtracted.
// "Not known yet" is explicit: known() only once `window` of samples has come in since the last
// (re)start; a step longer than max_gap, or a step backward, restarts it.
template <int N>
class SlopeEstimator {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  SlopeEstimator(double window_s, double max_gap_s)
      : tau_s_(window_s / 2.0), window_ns_(from_seconds(window_s)), max_gap_ns_(from_seconds(max_gap_s)) {}
  // One sample whose values changed by `change` since the previous sample (ignored on the first).
  void update(TimeNs time_ns, const Vector& change);
  void reset() { started_ = false; }
  // A window of time and at least three samples (a slope through two points is a difference).
  bool known() const { return started_ && last_ns_ - start_ns_ >= window_ns_ && count_ >= 3; }
  Vector slope_per_s() const;
  double weight() const { return s0_; }  // sum of weights: about rate x tau once settled

 private:
  double tau_s_;
  TimeNs window_ns_;
  TimeNs max_gap_ns_;
  bool started_ = false;
  TimeNs start_ns_ = 0;
  TimeNs last_ns_ = 0;
  long count_ = 0;                   // samples since the (re)start
  double s0_ = 0, s1_ = 0, s2_ = 0;  // sums of w, w x, w x^2 (x = t - t_newest, seconds)
  Vector sy_ = Vector::Zero();       // sum of w y (y = value - value_newest)
  Vector sxy_ = Vector::Zero();      // sum of w x y
  TimeNs decay_dt_ns_ = -1;          // the step decay_ was computed for (none yet)
  double decay_ = 0.0;
};

// Heading rate, deg/s: the slope of the unwrapped heading (changes taken across 0/360).
template <int N>
void SlopeEstimator<N>::update(TimeNs time_ns, const Vector& change) {
  if (!started_ || time_ns <= last_ns_ || time_ns - last_ns_ > max_gap_ns_) {
    started_ = true;
    start_ns_ = last_ns_ = time_ns;
    count_ = 1;
    s0_ = 1.0;
    s1_ = s2_ = 0.0;
    sy_.setZero();
    sxy_.setZero();
    return;
  }
  const TimeNs dt_ns = time_ns - last_ns_;
  const double dt = to_seconds(dt_ns);
  // Move the origin to the new sample (x -> x - dt, y -> y - change), then age every weight.
  sxy_ = sxy_ - change * s1_ - dt * sy_ + (dt * s0_) * change;
  s2_ = s2_ - 2.0 * dt * s1_ + dt * dt * s0_;
  s1_ -= dt * s0_;
  sy_ -= s0_ * change;
  // The weights' decay over this step: the same step as the last one (a recording at a fixed
  // rate) reuses the exp it already computed, bit for bit.
  if (dt_ns != decay_dt_ns_) {
    decay_dt_ns_ = dt_ns;
    decay_ = std::exp(-dt / tau_s_);
  }
  const double decay = decay_;
  s0_ = decay * s0_ + 1.0;  // the new sample: weight 1 at x = 0, y = 0
  s1_ *= decay;
  s2_ *= decay;
  sy_ *= decay;
  sxy_ *= decay;
  last_ns_ = time_ns;
  ++count_;
}

template <int N>
typename SlopeEstimator<N>::Vector SlopeEstimator<N>::slope_per_s() const {
  const double spread = s0_ * s2_ - s1_ * s1_;  // s0^2 x the weighted variance of time: >= 0
  if (!started_ || !(spread > 0.0)) return Vector::Zero();
  return (s0_ * sxy_ - s1_ * sy_) / spread;
}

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
