#include "components/accel_monitor/accel_monitor.hpp"

#include "interfaces/frames.hpp"
#include "interfaces/units.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace strapdown {

AccelMonitor::AccelMonitor(const MonitorConfig& config, const AttitudeConfig& attitude, SolutionQueue& in,
                           SolutionQueue& out)
    : in_(in),
      out_(out),
      gates_(config),
      accel_threshold_g_(config.accel_threshold_g),
      accel_roughness_g_(config.accel_roughness_g),
      accel_average_s_(config.accel_average_s),
      hold_ns_(from_seconds(config.hold_time_s)),
      sustained_turn_rate_deg_s_(config.sustained_turn_rate_deg_s),
      sustained_tau_s_(config.sustained_turn_window_s / 2.0),
      full_window_var_per_density_(1.0 / (4.0 * sustained_tau_s_ * sustained_tau_s_ * sustained_tau_s_)),
      rate_tau_s_(attitude.heading_rate_window_s / 2.0),
      sustained_rate_(config.sustained_turn_window_s, attitude.max_sample_gap_s) {}

void AccelMonitor::run(const FrameContext& /*frame*/) {
  // Amended in place in the input queue and copied once, into the next.
  AttitudeSolution* solution = in_.front_latest();
  if (solution == nullptr) return;  // attitude_heading always publishes; nothing to gate
  assess(*solution);
  out_.push(*solution);
  in_.pop_front();
}

namespace {
// A load above the threshold held this long is not a gust's crest (in the cruise profile's chop
// none lasted 0.3 s) but a sustained one -- a take-off run's 0.25 g is |a| = 1.031 g, which the
// window's mean reaches only 3.6 s later.
constexpr double kSustainedExcess_s = 0.3;
}  // namespace

bool AccelMonitor::accel_quiet(const AttitudeSolution& s) {
  const double excess_g = s.acc_filtered_g.norm() - 1.0;
  const double dt_s = to_seconds(s.time_ns - last_time_ns_);
  last_time_ns_ = s.time_ns;
  if (!(std::abs(excess_g) <= accel_threshold_g_)) {
    if (excess_since_ns_ < 0 || s.time_ns < excess_since_ns_) excess_since_ns_ = s.time_ns;
  } else {
    excess_since_ns_ = -1;
  }
  const bool sustained_excess = excess_since_ns_ >= 0 && to_seconds(s.time_ns - excess_since_ns_) >= kSustainedExcess_s;
  // Start again where the window would mix what it should not: before the rates are known
  // (start-up, a gap: the low-passed force is still settling from its first sample), after a
  // time step backwards or longer than the window, or on a value that is not finite.
  if (!std::isfinite(excess_g) || !s.rates_known || dt_s < 0.0 || dt_s > accel_average_s_) {
    sum_w_ = sum_x_g_ = sum_xx_g2_ = 0.0;
    return std::isfinite(excess_g) && std::abs(excess_g) <= accel_threshold_g_;
  }
  // e^(-dt/T) to first order, T / (T + dt): a division, not an exp, per sample (as the AHRS's
  // low-passes); the window is 5 % longer at 10 Hz, the same at 100 Hz and above.
  const double decay = accel_average_s_ / (accel_average_s_ + dt_s);
  sum_w_ = sum_w_ * decay + 1.0;
  sum_x_g_ = sum_x_g_ * decay + excess_g;
  sum_xx_g2_ = sum_xx_g2_ * decay + excess_g * excess_g;
  const double mean_g = sum_x_g_ / sum_w_;
  const double variance_g2 = std::max(0.0, sum_xx_g2_ / sum_w_ - mean_g * mean_g);
  return !sustained_excess && std::abs(mean_g) <= accel_threshold_g_ &&
         variance_g2 <= accel_roughness_g_ * accel_roughness_g_;
}

namespace {
// The heading's scatter about the gentle-turn line is averaged over this long: long enough to be
// a measurement of the sensor, short enough to follow vibration or rough air coming and going.
constexpr double kHeadingNoiseAverage_s = 10.0;
// A slope this many of its own sigmas from zero is a turn, not the sensor's noise: a 4-sigma
// excursion of a slope correlated over a few seconds comes about once in hours.
constexpr double kSignificance_sigma = 4.0;
constexpr double kRateNoise_sigma = 3.0;  // the turn gate's own rate: see noise_measured
constexpr double kRateNoiseCap = 2.0;     // that lift at most this many times the turn threshold
// The noise is judged only after this much of it: a few samples' scatter could be near zero.
constexpr double kNoiseMeasured_s = 2.0;
constexpr double kNoiseBlock_s = 0.5;
constexpr double kNoiseClip_sigma = 3.0;
// After a turn the line, started again, must rule out a turn of this many times the threshold
// before the outputs are valid: 0.45 deg/s (4 deg of bank at 160 kt) -- done within the hold on
// the note's sensors, 2.3 s after a turn on a compass with 1 deg of heading noise at 100 Hz.
constexpr double kResolvedAfterTurn = 3.0;
// A gentle turn ends when its slope is back within this share of the limit (hysteresis).
constexpr double kGentleTurnEnds = 0.5;
// After the last restart the roll-out's transient lasts about this long.
constexpr double kRollOutTransient_s = 2.0;
// The block means measure the density 1.8x low (the line absorbs some of the noise it is fitted
// to): measured on MEMS flights at 50, 100 and 285.7 Hz, the full window's slope scattered by
// 1.33-1.34x the sigma predicted from the uncorrected density.
constexpr double kDensityCalibration = 1.8;
}  // namespace

AccelMonitor::GentleTurn AccelMonitor::gentle_turn(const AttitudeSolution& s) {
  if (!(sustained_turn_rate_deg_s_ > 0.0)) return GentleTurn::kQuiet;  // off by config (0)
  const double dt_s = to_seconds(s.time_ns - last_heading_ns_);
  if (!s.rates_known || !std::isfinite(s.heading_mag_deg) || !have_heading_ || dt_s <= 0.0) {
    // No heading, a gap or a step back: the rates are unknown and the turn gate already judges
    // that; the line starts again from the next heading -- and, as after a turn, the outputs wait
    // for it to rule out a gentle turn (the plain hold ends while the line is 2 s old, too young
    // to see a 1 deg/s turn). Not before the noise is measured: that is start-up.
    restart_line(s.time_ns, noise_time_s_ >= kNoiseMeasured_s);
    have_heading_ = s.rates_known && std::isfinite(s.heading_mag_deg);
    last_heading_deg_ = s.heading_mag_deg;
    last_heading_ns_ = s.time_ns;
    return resolving_after_turn_ ? GentleTurn::kResolving : GentleTurn::kQuiet;
  }
  // The change across 0/360 taken the short way (at any sample rate a heading moves < 180 deg).
  const double change_deg = wrap_180(s.heading_mag_deg - last_heading_deg_);
  last_heading_deg_ = s.heading_mag_deg;
  last_heading_ns_ = s.time_ns;
  // A roll shows as a jump of the compass heading (by the bank's tilt error; away from north and
  // south it shows in the dip instead), and the line would learn that and carry it a window
  // past: the roll-in's jump cancelled a 1 deg/s turn's slope 12 s into the turn, the roll-out's
  // held a straight heading invalid for 11 s. So while the turn gate's heading rate is above its
  // limit the line starts again, and until it can rule out a gentle turn the outputs are held off.
  if (!gates_.heading_rate_quiet(s.heading_rate_deg_s, rate_noise_limit_deg_s_)) restart_line(s.time_ns, true);
  sustained_rate_.update(s.time_ns, Eigen::Matrix<double, 1, 1>(change_deg));
  const double span_s = sustained_rate_.span_s();
  // The heading's noise, measured where a slope feels it: at low frequency. The newest sample's
  // distance from the line, averaged over blocks of 0.5 s: for noise of density N (deg^2 s) a
  // block mean of length b scatters by N / b, whatever the noise's correlation -- while engine
  // vibration (aliased to 10-40 Hz and filtered) and per-sample scatter average out. (Taken as
  // white noise through the low-pass, the per-sample scatter of the simulator's 0.3 g engine
  // vibration held the heading invalid on every sample.) From a line of at least tau: a line through
  // a few samples nearly passes through them and would measure too little. Not while resolving
  // after a turn (once measured at all): that line holds the roll-out's transient, which is not
  // the sensor's noise.
  if (span_s >= sustained_tau_s_ && (!resolving_after_turn_ || noise_time_s_ < kNoiseMeasured_s)) {
    block_sum_deg_ += -sustained_rate_.fitted_change_now()(0);
    ++block_samples_;
    block_s_ += dt_s;
    if (block_s_ >= kNoiseBlock_s) {
      const double mean_deg = block_sum_deg_ / static_cast<double>(block_samples_);
      double density_deg2_s = mean_deg * mean_deg * block_s_;
      // Clipped at 3 sigma once measured: a roll-in's first half second (the heading jumps by
      // the tilt error before the turn gate closes) is not noise -- unclipped it raised the
      // measured noise 20x and kept a straight heading invalid 4 s after the next roll-out;
      // clipped, a real rise of the noise (vibration starting) is still followed within seconds
      // -- while the turn gate lets a line grow to tau: a rise that trips it every few seconds
      // is not measured, and the heading stays invalid on those trips, as without this gate.
      if (noise_time_s_ >= kNoiseMeasured_s) {
        density_deg2_s = std::min(density_deg2_s, kNoiseClip_sigma * kNoiseClip_sigma * noise_sum_deg2_s_ / noise_sum_w_);
      }
      const double decay = kHeadingNoiseAverage_s / (kHeadingNoiseAverage_s + block_s_);
      noise_sum_w_ = noise_sum_w_ * decay + 1.0;
      noise_sum_deg2_s_ = noise_sum_deg2_s_ * decay + density_deg2_s;
      noise_time_s_ += block_s_;
      block_sum_deg_ = 0.0;
      block_samples_ = 0;
      block_s_ = 0.0;
      if (noise_time_s_ >= kNoiseMeasured_s) noise_measured(kDensityCalibration * noise_sum_deg2_s_ / noise_sum_w_);
    }
  }
  // Its noise not measured yet (start-up: the first 4.5 s of headings): the turn gate judges
  // alone, and the heading is valid at rest within the hold, as before (held off until the noise
  // was measured, a MEMS compass at rest was first valid at 5.4 s instead of 2.9 s: the filters'
  // settling at start trips the turn gate once).
  if (noise_time_s_ < kNoiseMeasured_s) return GentleTurn::kQuiet;
  if (cannot_defend_) return GentleTurn::kTurning;
  // Not a line yet after a turn: held off.
  if (sustained_rate_.samples() < 4) return resolving_after_turn_ ? GentleTurn::kResolving : GentleTurn::kQuiet;
  // The slope's noise from the heading's: noise of density N gives an exponentially weighted
  // slope variance N / (4 tau^3), and a line through a span S shorter than that 12 N / S^3.
  // Judged in squares: no square root a sample.
  const double slope_var = density_deg2_s_ * (12.0 / (span_s * span_s * span_s) + full_window_var_per_density_);
  const double noise_limit2 = kSignificance_sigma * kSignificance_sigma * slope_var;
  const double rate_deg_s = sustained_rate_.slope_per_s()(0);
  if (resolving_after_turn_) {
    // The roll-out's last transient (the tilt error unwinding from the heading) is in the line
    // until it has passed: while the line can see it, more than 3x the threshold, it starts
    // again. Resolving runs alongside the hold (it is a hold-off, not a gate): after a
    // standard-rate turn on the note's sensors it is done before the hold is.
    // Resolved when the line rules out a turn of 3x the threshold -- its slope plus its noise
    // within that, not its slope alone: a young line's slope within its noise still allows a
    // turn of twice the noise (measured: a 0.5 deg/s turn valid 3.2 deg off after a flicker of
    // the turn gate).
    const double resolved_deg_s = kResolvedAfterTurn * sustained_turn_rate_deg_s_;
    const double noise_limit_deg_s = std::sqrt(noise_limit2);
    if (!(std::abs(rate_deg_s) + noise_limit_deg_s <= resolved_deg_s)) {
      if (noise_limit_deg_s <= resolved_deg_s && !(std::abs(rate_deg_s) <= resolved_deg_s)) {
        // A line that sees more than 3x the threshold: within the roll-out's transient, start
        // again; later it is a turn, and the line goes on (starting it again and again would
        // draw lots until the noise let one through: measured, a 0.5 deg/s turn valid 3.2 deg off).
        if (to_seconds(s.time_ns - restarted_ns_) < kRollOutTransient_s) {
          restart_line(restarted_ns_, true);  // the transient's 2 s still count from the turn
          return GentleTurn::kResolving;
        }
        return GentleTurn::kTurning;
      }
      return GentleTurn::kResolving;
    }
    resolving_after_turn_ = false;
  }
  // Once a gentle turn is seen it ends at half the limit: a turn near the limit would otherwise
  // flicker across it in the noise, each flicker a valid window after the hold (measured: a
  // 0.2 deg/s turn at 160 kt, dip 70, valid 4.8 deg off).
  const bool hysteresis = in_gentle_turn_ && span_s >= 2.0 * sustained_tau_s_;  // a line of a window: a held turn
  const double share = hysteresis ? kGentleTurnEnds : 1.0;
  const double limit2 = std::max(sustained_turn_rate_deg_s_ * sustained_turn_rate_deg_s_, noise_limit2) * share * share;
  in_gentle_turn_ = !(rate_deg_s * rate_deg_s <= limit2);  // not finite: a turn
  return in_gentle_turn_ ? GentleTurn::kTurning : GentleTurn::kQuiet;
}

void AccelMonitor::restart_line(TimeNs now_ns, bool resolve) {
  sustained_rate_.reset();
  in_gentle_turn_ = false;
  // A partial block of distances from the old line is not mixed with the new line's.
  block_sum_deg_ = 0.0;
  block_samples_ = 0;
  block_s_ = 0.0;
  if (resolve) {
    resolving_after_turn_ = true;
    restarted_ns_ = now_ns;
  }
}

void AccelMonitor::noise_measured(double density_deg2_s) {
  density_deg2_s_ = density_deg2_s;
  // The turn gate's own rate (tau = its window / 2) has the same noise: 3 sigma of it is its
  // floor -- 3, not 4: on a MEMS compass at 100 Hz 4 sigma is 1.6-2 deg/s, above the 1.5
  // threshold, and a roll-in was flagged later (3.06 deg of heading on its last valid sample,
  // 2.92 before); at 50 Hz 3 sigma still lifts it above the noise (level: valid 57-66 % -> 96-98 %).
  // Capped at twice the threshold: lifted further (a compass that can still see a 0.45 deg/s
  // turn on the long window can have 3 sigma of 5 deg/s on the short one) a standard-rate roll-in
  // would no longer restart the line; its noise's crests above the cap trip the gate, honestly.
  rate_noise_limit_deg_s_ =
      std::min(kRateNoiseCap * gates_.turn_rate_threshold_deg_s(),
               kRateNoise_sigma * std::sqrt(density_deg2_s / (4.0 * rate_tau_s_ * rate_tau_s_ * rate_tau_s_)));
  // A compass whose noise hides a turn of 3x the threshold even on a full window cannot defend
  // its heading against one (4 deg of bank at 160 kt; a 10 Hz compass with 4 deg of heading
  // noise): not quiet, whatever its slope says.
  const double floor_deg_s = kSignificance_sigma * std::sqrt(density_deg2_s * full_window_var_per_density_);
  cannot_defend_ = !(floor_deg_s <= kResolvedAfterTurn * sustained_turn_rate_deg_s_);
}

namespace {
// The field's direction over this long is what the compass solution's low-passed inputs follow
// at once; a turn of the field away from where it last stood still beyond kFieldTurnFloor_rad (or
// five sigma of the sensor's own scatter, at most kFieldTurnCap_rad) is the body turning faster
// than that solution follows.
constexpr double kFieldFastTau_s = 0.05;
constexpr double kFieldStillTau_s = 2.0;
// Steady this long at a new direction: still there. No longer than the turn gate's own memory of a
// turn (its 0.8 s rate window and the 0.2 s filters): 2 s held the heading invalid 0.3 s longer
// after a standard-rate turn's roll-out than the turn gate does.
constexpr double kFieldSteady_s = 1.0;
constexpr double kFieldNoiseTau_s = 10.0;
constexpr double kFieldSlowTau_s = 6.0;  // a slower mean: the still one is moving if they part
constexpr double kFieldMeanMoving_rad = 1.5 * kRadPerDeg;
constexpr double kFieldTurnFloor_rad = 3.0 * kRadPerDeg;
constexpr double kFieldTurnCap_rad = 6.0 * kRadPerDeg;
constexpr double kFieldTurnSigma = 5.0;
constexpr double kFieldGap_s = 0.5;  // a longer step (or one backwards) starts the gate again
// The square of the angle between two directions, as its sine's square (the same to 0.1 % at the
// few degrees judged here; no atan2, no square root: this runs every sample). Beyond 90 deg: 1.
double angle_sq_rad2(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  if (a.dot(b) <= 0.0) return 1.0;
  return a.cross(b).squaredNorm() / (a.squaredNorm() * b.squaredNorm());
}
double lowpass_alpha(double dt_s, double tau_s) { return dt_s / (tau_s + dt_s); }
}  // namespace

bool AccelMonitor::field_rotating(const AttitudeSolution& s) {
  const double norm = s.mag_cal_G.norm();
  if (!(norm > 1e-6) || !s.mag_cal_G.allFinite()) {
    field_last_ns_ = -1;
    return false;
  }
  const Eigen::Vector3d u = s.mag_cal_G / norm;
  const double dt_s = field_last_ns_ < 0 ? -1.0 : to_seconds(s.time_ns - field_last_ns_);
  field_last_ns_ = s.time_ns;
  if (dt_s <= 0.0 || dt_s > kFieldGap_s) {
    // First sample, a gap, time backwards: start again from here. Not "quiet" by itself: the
    // turn gate's rates are not known after a gap either (rates_known), which keeps it closed.
    field_fast_ = field_still_ = field_steady_ = field_previous_ = field_slow_ = u;
    field_steady_s_ = 0.0;
    return false;
  }
  // The limit is five sigma of the fast direction's scatter about the still one, from two
  // measures: the sensor's noise from successive samples (half the mean square step, which a
  // rotation barely changes: (rate x dt)^2, 0.04 deg^2 at 20 deg/s and 100 Hz against MEMS
  // noise's ~1.3 deg^2), as a low-pass of white noise scatters (alpha / (2 - alpha) of it); and
  // the scatter itself -- a chop's rocking, which the compass solution follows well enough --
  // measured only where the body has stood still a while and the still mean is not moving (it
  // and a 6 s mean agree within 1.5 deg). Measured without that last condition, a slow turn was
  // taken for rocking and raised the limit until a hand's 50 deg/s roll passed unseen (found by
  // review, 2026-12-25). At most 6 deg.
  const double a_fast = lowpass_alpha(dt_s, kFieldFastTau_s);
  field_noise_rad2_ += lowpass_alpha(dt_s, kFieldNoiseTau_s) *
                       (0.5 * (u - field_previous_).squaredNorm() - field_noise_rad2_);
  field_previous_ = u;
  field_slow_ += lowpass_alpha(dt_s, kFieldSlowTau_s) * (u - field_slow_);
  const double noise_scatter_rad2 = field_noise_rad2_ * a_fast / (2.0 - a_fast);
  const double fast_scatter_rad2 = std::max(noise_scatter_rad2, field_scatter_rad2_);
  const double limit_rad2 = std::clamp(kFieldTurnSigma * kFieldTurnSigma * fast_scatter_rad2,
                                       kFieldTurnFloor_rad * kFieldTurnFloor_rad, kFieldTurnCap_rad * kFieldTurnCap_rad);
  field_fast_ += a_fast * (u - field_fast_);
  // The mean since the direction last moved away from it: where the body has come to rest.
  if (angle_sq_rad2(field_fast_, field_steady_) > limit_rad2) {
    field_steady_ = field_fast_;
    field_steady_s_ = 0.0;
  } else {
    field_steady_ += lowpass_alpha(dt_s, kFieldStillTau_s) * (u - field_steady_);
    field_steady_s_ += dt_s;
  }
  const double away_rad2 = angle_sq_rad2(field_fast_, field_still_);
  const bool rotating = away_rad2 > limit_rad2;
  if (!rotating) {
    field_still_ += lowpass_alpha(dt_s, kFieldStillTau_s) * (u - field_still_);
  }
  // Where it cannot be measured (moving, or the still mean moving) it returns to the sensor's
  // own: what a turn's first seconds put into it does not stay.
  const bool scatter_measurable = !rotating && field_steady_s_ >= kFieldSteady_s &&
                                  angle_sq_rad2(field_still_, field_slow_) < kFieldMeanMoving_rad * kFieldMeanMoving_rad;
  field_scatter_rad2_ += lowpass_alpha(dt_s, kFieldNoiseTau_s) *
                         ((scatter_measurable ? away_rad2 : noise_scatter_rad2) - field_scatter_rad2_);
  if (rotating && field_steady_s_ >= kFieldSteady_s) field_still_ = field_steady_;
  return rotating;
}

void AccelMonitor::assess(AttitudeSolution& s) {
  if (!started_) {
    // At start-up nothing has been quiet for the hold time yet.
    started_ = true;
    last_disturbed_ns_ = last_tilt_disturbed_ns_ = s.time_ns;
  }
  // Judged on the low-passed specific force; a rate not known yet is not a quiet rate.
  if (!accel_quiet(s)) s.flags |= flag::kAccelGate;
  // With a usable gyro the AHRS sees turns on the gyro itself (gentle ones too) and its alignment
  // and fallbacks were measured with the turn gate as it is without these two rules; the line
  // and its noise run on, so a gyro fault (the compass-only solution published) finds them ready.
  const bool gyro_usable = s.gyro_present && (s.flags & flag::kGyroFaults) == 0;
  const GentleTurn verdict = gentle_turn(s);
  const GentleTurn gentle = gyro_usable ? GentleTurn::kQuiet : verdict;
  const double rate_noise_deg_s = gyro_usable ? 0.0 : rate_noise_limit_deg_s_;
  // Followed on every sample (a gyro fault then finds it ready, as the gentle-turn line); judged
  // only without a usable gyro.
  const bool rotating = field_rotating(s) && !gyro_usable;
  if (gentle == GentleTurn::kTurning || rotating ||
      !gates_.turn_quiet(s.heading_rate_deg_s, s.dip_rate_deg_s, s.rates_known, rate_noise_deg_s)) {
    s.flags |= flag::kTurnGate;
  }

  // Time going backward (a clock fault) restarts the holds from now rather than from a future
  // instant, which would hold the outputs invalid for as long as the jump.
  if (s.time_ns < last_disturbed_ns_) last_disturbed_ns_ = s.time_ns;
  if (s.time_ns < last_tilt_disturbed_ns_) last_tilt_disturbed_ns_ = s.time_ns;
  const FlagWord disturbing = flag::kHeadingInvalidating & ~flag::kHoldOff;
  if (s.flags & disturbing) {
    last_disturbed_ns_ = s.time_ns;
  } else if (s.time_ns - last_disturbed_ns_ < hold_ns_ || gentle == GentleTurn::kResolving) {
    s.flags |= flag::kHoldOff;
  }
  // The attitude's own hold: only what touches the tilt restarts it (a magnetic disturbance
  // does not). Its hold-off is always inside the heading's, so kHoldOff already says it.
  bool tilt_held = false;
  if (s.flags & flag::kAttitudeInvalidating) {
    last_tilt_disturbed_ns_ = s.time_ns;
  } else {
    tilt_held = s.time_ns - last_tilt_disturbed_ns_ < hold_ns_ || gentle == GentleTurn::kResolving;
  }
  s.attitude_valid = s.attitude_valid && (s.flags & flag::kAttitudeInvalidating) == 0 && !tilt_held;
  s.heading_valid = (s.flags & flag::kHeadingInvalidating) == 0;
  s.heading_true_valid = (s.flags & flag::kTrueHeadingInvalidating) == 0;
  ++counters_.assessed;
  if (s.flags & flag::kAccelGate) ++counters_.accel_gate;
  if (s.flags & flag::kTurnGate) ++counters_.turn_gate;
  if (s.flags & flag::kHoldOff) ++counters_.held_off;
  if (!s.heading_valid) ++counters_.heading_invalid;
  if (!s.attitude_valid) ++counters_.attitude_invalid;
}

}  // namespace strapdown
