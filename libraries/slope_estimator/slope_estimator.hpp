// slope_estimator: a least-squares line against time, exponentially weighted, O(1) a sample. Used
// for the compass heading's rate (components/attitude_heading) and the AHRS's first heading
// (components/ahrs: the line through the compass before the snap).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "interfaces/clock_port.hpp"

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
  // The fitted line's value at the newest sample, less that sample's own value (a noisy newest
  // sample is pulled back to the line): add it to the newest value for the line's estimate now.
  Vector fitted_change_now() const;
  double weight() const { return s0_; }  // sum of weights: about rate x tau once settled
  // Seconds of samples since the last (re)start.
  double span_s() const { return started_ ? to_seconds(last_ns_ - start_ns_) : 0.0; }
  long samples() const { return started_ ? count_ : 0; }  // since the last (re)start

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

template <int N>
typename SlopeEstimator<N>::Vector SlopeEstimator<N>::fitted_change_now() const {
  if (!started_) return Vector::Zero();
  // The line through the weighted means: y(0) = mean y - slope * mean x (x = 0 is the newest).
  return (sy_ - slope_per_s() * s1_) / s0_;
}


}  // namespace strapdown
