// accel_monitor: flags the heading -- and, in compass-only mode, pitch and roll -- invalid while
// the tilt reference is corrupted. Independent gates, each its own flag bit:
//   accel gate: the load factor |a_lp| (a_lp the low-passed specific force: engine vibration is
//               filtered out first) judged over an exponential window of accel_average_s:
//               | mean - 1 g | > accel_threshold_g (a pull-up, a turn's load), its rms about the
//               mean > accel_roughness_g (rough air), or one sample's excess held 0.3 s (a
//               take-off run just above the threshold). A load along the vertical does not tilt
//               it, so the crests of zero-mean chop are not judged one by one.
//   turn gate:  |heading rate| > turn_rate_threshold_deg_s (coordinated turns, which the accel
//               gate misses: a standard-rate turn at 60 kt raises |a| by only 1.3 %), or the
//               measured dip changing faster than dip_rate_threshold_deg_s (the accelerometer no
//               longer follows the attitude: roll-in, roll-out), or either rate not known yet;
//               or the field's direction leaving where it stood still by 3 deg (the body picked
//               up and turned faster than the compass solution follows; compass only);
//               or a gentle turn held: the heading's slope over sustained_turn_window_s above
//               sustained_turn_rate_deg_s and above its own noise (a 1 deg/s turn at 160 kt
//               banks 8 deg under the 1.5 deg/s threshold, and the accelerometer reads level).
// The heading becomes valid again only after every gate, and every other heading-invalidating
// condition, has been quiet for hold_time_s; pitch and roll after the tilt gates (accel, turn,
// accelerometer faults, no sample) have been quiet for hold_time_s.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "interfaces/queues.hpp"
#include "libraries/motion_gates/motion_gates.hpp"
#include "libraries/node_config/node_config.hpp"
#include "libraries/slope_estimator/slope_estimator.hpp"
#include "interfaces/runnable.hpp"

namespace strapdown {

class AccelMonitor final : public Runnable {
 public:
  // attitude: the heading rate's window (whose noise the monitor measures) and the largest sample gap.
  AccelMonitor(const MonitorConfig& config, const AttitudeConfig& attitude, SolutionQueue& in, SolutionQueue& out);
  void run(const FrameContext& frame) override;

  // Applies the gates and the hold time to one solution (used by run and by tests).
  void assess(AttitudeSolution& solution);

  // Telemetry (the one shape every component has): how often each gate held the outputs invalid,
  // so an installer sees a gate that never lets a real sensor through (the run summary prints it).
  struct Counters {
    std::uint64_t assessed = 0;           // solutions gated
    std::uint64_t accel_gate = 0;         // of them with the accel gate closed
    std::uint64_t turn_gate = 0;          // with the turn gate closed (rate, dip rate, or not known yet)
    std::uint64_t held_off = 0;           // quiet, but inside the hold time after a disturbance
    std::uint64_t heading_invalid = 0;    // heading not valid, for any reason
    std::uint64_t attitude_invalid = 0;   // pitch/roll not valid, for any reason
  };
  const Counters& counters() const { return counters_; }

 private:
  bool accel_quiet(const AttitudeSolution& s);
  // The gentle-turn gate's verdict: quiet; a gentle turn (or a compass too noisy to see one:
  // the turn gate closes); or, after a turn, its line not yet able to see one (a hold-off).
  enum class GentleTurn { kQuiet, kTurning, kResolving };
  GentleTurn gentle_turn(const AttitudeSolution& s);
  // The field turning in the body faster than the compass solution follows it (compass only):
  // the body picked up and turned, a roll-in. See the README.
  bool field_rotating(const AttitudeSolution& s);
  void noise_measured(double density_deg2_s);  // a new measure of the heading's noise density
  // Starts the line again; resolve: the outputs wait for it to rule out a gentle turn.
  void restart_line(TimeNs now_ns, bool resolve);

  SolutionQueue& in_;
  SolutionQueue& out_;
  MotionGates gates_;
  double accel_threshold_g_;
  double accel_roughness_g_;
  double accel_average_s_;
  // The load factor's window: sums of w, w*x, w*x^2 with x = |a_lp| - 1 g and w = e^(-age/T).
  double sum_w_ = 0.0, sum_x_g_ = 0.0, sum_xx_g2_ = 0.0;
  TimeNs last_time_ns_ = 0;
  TimeNs excess_since_ns_ = -1;  // since when | |a_lp| - 1 g | has been above accel_threshold_g; < 0: not
  TimeNs hold_ns_;
  // The gentle-turn gate: the heading's slope over a longer window, restarted while the turn gate
  // sees a turn (so it does not carry a turn's rate past the roll-out), judged against the larger
  // of its threshold and 4 sigma of its own noise (measured from the heading's distance from the line).
  double sustained_turn_rate_deg_s_;
  double sustained_tau_s_;
  double full_window_var_per_density_;  // 1 / (4 tau^3): the full window's slope variance per density
  double rate_tau_s_;                   // the turn gate's heading rate: its slope's tau (window / 2)
  double rate_noise_limit_deg_s_ = 0.0;  // 3 sigma of that rate's noise, capped (0: not measured yet)
  SlopeEstimator<1> sustained_rate_;
  bool have_heading_ = false;
  double last_heading_deg_ = 0.0;
  TimeNs last_heading_ns_ = 0;
  // The heading's noise density about the line (deg^2 s), from block means: sums of w, w N.
  double noise_sum_w_ = 0.0, noise_sum_deg2_s_ = 0.0;
  double noise_time_s_ = 0.0;  // seconds of samples in that average
  double density_deg2_s_ = 0.0;  // the last measure of it (calibrated), deg^2 s
  bool cannot_defend_ = false;   // that noise hides a turn of 3x the threshold on a full window
  double block_sum_deg_ = 0.0;  // the block being filled: sum of distances from the line,
  long block_samples_ = 0;      // its samples
  double block_s_ = 0.0;        // and its length, s
  bool in_gentle_turn_ = false;        // the gate closed by the line's slope (ends at half the limit)
  bool resolving_after_turn_ = false;  // the line restarted (a turn, a gap) and not yet able to rule out a gentle turn
  TimeNs restarted_ns_ = 0;            // the line's last restart by a turn
  // The field's direction in the body over 0.05 s; where it last stood still (2 s, not updated
  // while it turns); its mean since it last moved away by more than the limit (2 s, restarted
  // then); the previous sample's, and the sensor's noise per sample from the steps (rad^2).
  Eigen::Vector3d field_fast_{0, 0, 0};
  Eigen::Vector3d field_still_{0, 0, 0};
  Eigen::Vector3d field_steady_{0, 0, 0};
  Eigen::Vector3d field_previous_{0, 0, 0};
  Eigen::Vector3d field_slow_{0, 0, 0};  // over 6 s: the still mean is moving where they part
  double field_noise_rad2_ = 0.0;
  double field_scatter_rad2_ = 0.0;  // the fast direction's scatter about the still one, measured at rest
  double field_steady_s_ = 0.0;  // time the fast direction has stayed near field_steady_
  TimeNs field_last_ns_ = -1;    // < 0: no field yet (or after a gap)
  bool started_ = false;
  TimeNs last_disturbed_ns_ = 0;       // last time anything made the heading invalid
  TimeNs last_tilt_disturbed_ns_ = 0;  // last time the accelerometer was no gravity reference
  Counters counters_{};
};

}  // namespace strapdown
