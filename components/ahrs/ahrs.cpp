#include "components/ahrs/ahrs.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "interfaces/frames.hpp"
#include "libraries/heading_math/heading_math.hpp"

namespace strapdown {
namespace {
constexpr double kStandardGravity_m_s2 = 9.80665;
constexpr double kMsPerKt = 0.514444;
// |f| is low-passed before it weighs the accelerometer: engine vibration (40/80 Hz, aliased to
// 20 Hz at 100 Hz sampling) averages out, a sustained pull-up or gust does not.
constexpr double kAccNormTau_s = 0.5;
// While aligning, a steady |f| above 1 g is a bank held (1/cos(8 deg) = 1.0098): not a vertical.
constexpr double kAccNormSlowTau_s = 10.0;
constexpr double kAlignSteadyExcess_g = 0.01;
// The rate about the vertical is low-passed before it says "turning": gust yaw oscillates about
// zero within a second, a turn lasts.
constexpr double kTurnRateTau_s = 1.0;
// The rate across the vertical (rolling, pitching), low-passed as a vector: a roll-in (5 deg/s for
// three seconds) passes, turbulence's rocking about a mean averages down. At this rate the
// accelerometer's weight is 0: in a roll-in it already reads the growing bank as level, seconds
// before the rate about the vertical says "turn".
constexpr double kTiltRateTau_s = 1.0;
constexpr double kTiltRateTolerance_dps = 1.0;
// The gyro's rate moving away from its 2 s mean by this much, while aligning: the body is moving and
// the compass-only solution lags it (0.6 deg at 0.2 s of lag) -- vibration's lines are far
// below it after the 0.05 s low-pass, a roll-in at 3 deg/s or more is above it.
constexpr double kGyroFastTau_s = 0.05;
constexpr double kGyroStillTau_s = 2.0;
constexpr double kGyroSteady_s = 2.0;
constexpr double kAligningMotion_dps = 3.0;
// Beyond this the motion is a hand's or a vehicle's on the ground, not flight (light turbulence
// rocks at ~2 deg/s, moderate ~5): the 10 s turn means skip it -- while aligning beyond 10 deg/s,
// aligned beyond 30 (the simulator's light-turbulence gusts pass 10 deg/s against the still rate,
// and skipping them moved a gentle turn's heading in light turbulence 2.45 -> 3.28 deg off, valid).
constexpr double kAligningHandledMotion_dps = 10.0;
constexpr double kAlignedHandledMotion_dps = 30.0;
constexpr double kSustainedTurnTau_s = 10.0;
constexpr double kLateralTiltTolerance_rad = 1.0 * kRadPerDeg;
constexpr double kCompassAgreeShare = 0.5;
constexpr double kUnconfirmedTurnLimit_s = 30.0;
constexpr double kSustainedTurnTolerance_dps = 0.6;
constexpr double kConfirmedTurn_dps = 0.5;  // a turn the gyro and the compass both see over 10 s
// 10 s, as the turn it must tell apart: shorter, a roll-in's bank (read as level by the
// accelerometer) trips it before the turn is seen (tried at 3 s: three turn tests failed). A
// filter running away at 1.5 deg/s is then 15 deg past the average when caught.
constexpr double kLevelCheckTau_s = 10.0;
constexpr double kLevelCheckLateral_rad = 10.0 * kRadPerDeg;
// Along the axis a take-off run (0.25-0.3 g for half a minute: 14-17 deg over 10 s) and speed
// changes are real accelerations: only a filter far gone is caught there.
constexpr double kLevelCheckAlong_rad = 20.0 * kRadPerDeg;
constexpr double kLevelCheckNorm_g = 0.05;
// Mahony gains (1/s): fast while aligning, then slow enough that short accelerations the weights
// miss move the attitude little (tau = 1 / kp = 5 s); bias integrators critically damped on tilt
// (sqrt(ki) = 0.1 rad/s) and near it on heading (0.045 rad/s).
constexpr ahrs::MahonyFilter::Gains kMahonyAligning{1.0, 0.05, 0.2, 0.005};
constexpr ahrs::MahonyFilter::Gains kMahonyNormal{0.2, 0.01, 0.05, 0.002};
// MEKF observation noise densities (rad sqrt(s)): at 100 Hz 0.005 rad sqrt(s) is 2.9 deg per
// sample for the gravity direction (turbulence and residual accelerations, not the sensor noise),
// 0.01 rad sqrt(s) is 5.7 deg per sample for the magnetic heading: slaving time constant of tens of
// seconds, as an HSI's slaved gyro.
constexpr double kGravityNoise_rad_rt_s = 0.005;
constexpr double kHeadingNoise_rad_rt_s = 0.01;
// The gravity observation's error measured from its innovations (process() has the why): their
// scatter about their own 5 s mean, as noise correlated over a second (turbulence's upsets).
constexpr double kGravityInnovationTau_s = 5.0;
constexpr double kGravityErrorCorrelation_s = 1.0;
constexpr double kGravityNoiseMaxRatio = 100.0;
// Aligning without gravity for this long (a turn flown while aligning: 2 deg/s of unknown bias
// for a minute), the alignment starts over from the accelerometer when gravity returns -- an
// alignment finished on a linearisation that broke leaves a bias wrong by degrees per second
// (measured: 2.5 deg/s after a 60 s turn flown while aligning, attitude 22 deg off). Gravity that
// comes and goes (turbulence, vibration trips the compass chain's gates) does not restart it.
constexpr double kAlignGravityGapLimit_s = 10.0;
// The gyro against the magnetometer: over each window, the field measured through it, carried back
// by the gyro's rotation (bias removed) to the window's start, must stay put: the mean of the
// first half and of the second (3 s apart on average) agree within the tolerance. A bias
// estimate wrong by degrees per second -- which then reads as a turn and keeps gravity out for good
// -- fails this at once; the magnetometer needs no tilt, no heading and no reference for it. The
// allowance grows with the rotation for uncorrected hard iron (up to 10 % of the field).
constexpr double kFieldRotationWindow_s = 6.0;
constexpr double kFieldRotationTolerance_rad = 1.0 * kRadPerDeg;
constexpr double kFieldRotationHardIronShare = 0.1;
constexpr int kFieldWindowsMissedToRealign = 2;
// The gyro bias seen by the magnetometer (MEKF): over each window the field carried back by the
// bias-corrected gyro into the window's first body frame must stay put; a bias estimate db short
// of the truth makes it drift at db x u. Its least-squares slope is a measurement of the two bias
// axes across the field, with a sigma from the window's own scatter (the sensor's noise, whatever
// it is), an allowance for hard iron the calibration did not remove (it turns with the body: 2 %
// of the field times the slope of the gyro's own rotation) and a floor (residual soft iron,
// temperature). Without it the bias across the field is learned only from gravity -- and a
// sustained acceleration the accelerometer cannot tell from a tilt (a speed change: 0.08 g reads
// as 4.7 deg of pitch) is learned as a bias: measured, the cruise profile aligned with 0.23 deg/s
// of pitch bias and published a valid attitude 9.9 deg off and a valid free heading 20 deg off.
// Without a calibration the iron is unknown: hard iron up to the size of the Earth's field (what
// the calibrator accepts) turns with the body and reads as a rate of up to the rotation itself, so
// the allowance is the whole rotation (a turn's window then says next to nothing: straight
// flight, gusts and rest are where it measures), the floor is higher, and the update waits for
// the alignment (process()).
constexpr double kFieldDriftWindow_s = 5.0;
constexpr double kFieldDriftIronShare = 0.02;
constexpr double kFieldDriftUncalibratedIronShare = 1.0;
constexpr double kFieldDriftFloor_rad_s = 0.01 * kRadPerDeg;
constexpr double kFieldDriftUncalibratedFloor_rad_s = 0.03 * kRadPerDeg;
// A MEMS gyro's scale factor and axis misalignment (0.5 %: the simulator's MEMS preset) turn the
// carried-back field by that share of the rotation; a window that turns further than 45 deg from
// its start (hand-held motion, aerobatics -- a rate-one turn is 15 deg) is not used.
constexpr double kFieldDriftGyroScaleShare = 0.005;
constexpr double kFieldDriftMaxExcursion_rad = 45.0 * kRadPerDeg;
constexpr double kFieldDriftChi2Gate = 16.0;  // 4 sigma: a step or a disturbance in the window
// While aligning, a rate about the vertical within 1 deg/s + 3 sigma of the vertical bias is not
// taken for a turn. The sigma is the MEKF's own (the field drift measures it within seconds) but
// not below this floor: turbulence's yaw (moderate: about 1 deg/s after the 1 s low-pass) must
// not keep the filter from ever aligning, while a standard-rate turn (3 deg/s) stays a turn.
constexpr double kAligningTurnSigmaFloor_rad_s = 0.5 * kRadPerDeg;
// The compass against the gyro-carried heading: low-passed (1 s: a MEMS compass's 2-3 deg of
// heading noise per sample averages down) and refused beyond 5 deg plus three sigma of the
// filter's own heading.
constexpr double kCompassDisagreeTau_s = 1.0;
constexpr double kCompassDisagreeGate_rad = 5.0 * kRadPerDeg;
constexpr double kInitialTiltSigma_rad = 5.0 * kRadPerDeg;
// Until the heading is snapped to the compass its error is not a small angle; carried as one
// (sigma 180 deg) it leaks into the tilt through every correction. It is held modest instead:
// the snap replaces the heading and its variance.
constexpr double kUnalignedHeadingSigma_rad = 10.0 * kRadPerDeg;
// The specific force is low-passed (as a vector) before it becomes a direction: normalising each
// vibrating sample would rectify the vibration into a tilt.
constexpr double kAccVectorTau_s = 0.1;
// Innovation gate: a gravity direction further than this from the predicted one (plus three
// sigma of the MEKF's tilt) is an acceleration the weights missed -- a take-off run reads as
// atan(0.25) = 14 deg of nose-up -- and is not used. Rejected without a break for longer than the
// recovery time while |a| ~ 1 g and no turn: the prediction is what is wrong, and it is used again.
constexpr double kGravityGate_rad = 5.0 * kRadPerDeg;
constexpr double kGateRecovery_s = 30.0;
constexpr double kSnapHeadingSigma_rad = 2.0 * kRadPerDeg;
constexpr double kSnapFitMinTau_s = 1.0;
constexpr double kSnapFitSpan_s = 0.5;  // aligned samples before the snap: 2 sigma / sqrt(N) at the line's end
constexpr double kSnapFitMaxGap_s = 1.0;  // (a gap the AHRS itself calls one restarts it anyway)
constexpr double kHeadingRecovered_rad = 2.0 * kRadPerDeg;
// A step longer than this many sample periods (and than max_gap_s) is a gap; the period is a
// low-pass of the steps with this weight.
constexpr double kGapPeriods = 2.5;
constexpr double kSamplePeriodAlpha = 0.05;
// The MEKF says aligned when it can defend the attitude: tilt and horizontal bias known.
constexpr double kAlignedTiltSigma_rad = 0.6 * kRadPerDeg;
constexpr double kAlignedBiasSigma_rad_s = 0.05 * kRadPerDeg;

double lowpass_alpha(double dt_s, double tau_s) { return dt_s / (tau_s + dt_s); }
}  // namespace

Ahrs::Ahrs(const AhrsConfig& ahrs, const AttitudeConfig& attitude, const MonitorConfig& monitor, SolutionQueue& in,
           SolutionQueue& out, const CalibrationSource* calibration, AirspeedPort* airspeed)
    : calibration_(calibration),
      airspeed_(airspeed),
      in_(in),
      out_(out),
      config_(ahrs),
      pitch_limit_deg_(attitude.pitch_limit_deg),
      hold_time_s_(monitor.hold_time_s),
      // Weighted over the hold time (tau = window / 2): the line is of the last seconds (an
      // alignment that takes minutes moves the gyro-carried heading along a curve, not a line).
      snap_line_(2.0 * std::max(monitor.hold_time_s, kSnapFitMinTau_s), kSnapFitMaxGap_s) {
  mekf_.set_noise({deg_to_rad(config_.gyro_noise_dps_rt_Hz), deg_to_rad(config_.gyro_bias_drift_dps_per_rt_s),
                   kGravityNoise_rad_rt_s, kHeadingNoise_rad_rt_s});
}

void Ahrs::run(const FrameContext& /*frame*/) {
  // Amended in place in the input queue and copied once, into the next.
  AttitudeSolution* solution = in_.front_latest();
  if (solution == nullptr) return;
  process(*solution);
  out_.push(*solution);
  in_.pop_front();
}

double Ahrs::tilt_sigma_deg() const {
  return config_.filter == AhrsFilterKind::kMekf ? rad_to_deg(mekf_.tilt_sigma_rad()) : std::nan("");
}

Eigen::Quaterniond Ahrs::attitude() const {
  return config_.filter == AhrsFilterKind::kMekf ? mekf_.attitude() : mahony_.attitude();
}
Eigen::Vector3d Ahrs::bias_rad_s() const {
  return config_.filter == AhrsFilterKind::kMekf ? mekf_.bias() : mahony_.bias();
}

void Ahrs::filter_update(const ahrs::FilterInput& in) {
  if (config_.filter == AhrsFilterKind::kMekf) {
    mekf_.update(in);
  } else {
    mahony_.set_gains(attitude_aligned_ ? kMahonyNormal : kMahonyAligning);
    mahony_.update(in);
  }
}

void Ahrs::snap_heading(double heading_rad) {
  if (config_.filter == AhrsFilterKind::kMekf) {
    mekf_.set_heading(heading_rad, kSnapHeadingSigma_rad);
  } else {
    mahony_.set_heading(heading_rad);
  }
}

bool Ahrs::filter_converged() const {
  if (config_.filter != AhrsFilterKind::kMekf) return true;  // no covariance: the time decides
  return mekf_.tilt_sigma_rad() < kAlignedTiltSigma_rad && mekf_.bias_sigma_rad_s() < kAlignedBiasSigma_rad_s;
}

void Ahrs::restart(const AttitudeSolution& s) {
  // Start from the accelerometer's tilt (the compass chain's pitch and roll) and any heading: the
  // heading is snapped to the compass the first time the compass is trustworthy.
  const bool tilt_usable = (s.flags & flag::kAccFaults) == 0 && std::isfinite(s.pitch_deg) && std::isfinite(s.roll_deg);
  started_ = tilt_usable;
  if (!tilt_usable) return;
  ++counters_.alignments;
  const double heading = std::isfinite(s.heading_mag_deg) ? deg_to_rad(s.heading_mag_deg) : 0.0;
  const Eigen::Quaterniond q = ahrs::quaternion_from(heading, deg_to_rad(s.pitch_deg), deg_to_rad(s.roll_deg));
  mahony_.reset(q, Eigen::Vector3d::Zero());
  mekf_.reset(q, Eigen::Vector3d::Zero(), kInitialTiltSigma_rad, kUnalignedHeadingSigma_rad,
              deg_to_rad(config_.gyro_bias_initial_dps));
  last_time_ns_ = s.time_ns;
  acc_lp_g_ = s.acc_g.allFinite() ? s.acc_g : Eigen::Vector3d(0, 0, -1);
  acc_norm_lp_g_ = acc_lp_g_.norm();
  // acc_norm_slow_g_ is kept: it describes the flight, not the filter, and one vibrating sample
  // would be a poor start for a 10 s mean.
  rotation_window_s_ = -1.0;
  field_windows_missed_ = 0;
  drift_.t_s = -1.0;
  refused_drift_sigma_rad_s_ = -1.0;
  turn_rate_lp_rad_s_ = 0.0;
  raw_turn_lp_rad_s_ = 0.0;
  unconfirmed_turn_s_ = 0.0;
  tilt_rate_lp_rad_s_.setZero();
  gravity_nav_lp_ = Eigen::Vector3d(0, 0, 1);  // the filter starts from the accelerometer's tilt
  aligned_s_ = 0.0;
  gravity_innovation_lp_rad2_ = 0.0;
  gravity_innovation_mean_nav_.setZero();
  attitude_aligned_ = false;
  heading_aligned_ = false;
  heading_free_s_ = 0.0;
  attitude_free_s_ = 0.0;
  gate_rejected_s_ = 0.0;
  slaving_quiet_s_ = 0.0;
  compass_disagree_started_ = false;
  compass_disagrees_ = false;
  heading_recovering_ = false;
}

// A gap is judged against the sample period too: at 10 Hz with 5 % of time-stamp jitter half the
// steps are longer than the default 0.1 s, and the filter restarted at every other sample
// (measured on an independently generated flight: attitude valid on 16 % of it). The period is
// learnt from the steps themselves (a step 2.5 times the usual one is a gap, not a period), its
// first value capped at max_gap_s so that a first step that is a gap does not hide the next.
void Ahrs::learn_sample_period(double dt_s) {
  if (sample_period_s_ < 0.0) {
    sample_period_s_ = std::min(dt_s, config_.max_gap_s);
  } else if (dt_s < kGapPeriods * sample_period_s_) {
    sample_period_s_ += kSamplePeriodAlpha * (dt_s - sample_period_s_);
  }
}

double Ahrs::gap_limit_s() const {
  return sample_period_s_ < 0.0 ? config_.max_gap_s : std::max(config_.max_gap_s, kGapPeriods * sample_period_s_);
}

void Ahrs::fallback(AttitudeSolution& s) const {
  if (aligning_turn_hold_s_ > 0.0) {  // a turn both see, or motion the gyro sees: not a gravity reference
    s.attitude_valid = false;
    s.heading_valid = false;
    s.heading_true_valid = false;
  }
  s.heading_mode = s.heading_valid ? HeadingMode::kMagnetic : HeadingMode::kNone;
  s.flags |= flag::kAhrsAligning;
}

// Every field sample of a window is carried back by the gyro into the body frame of the window's
// start; the mean of the first half and of the second must agree (noise averages, no filter lag).
// One window that misses is as likely a step in the field (a load switched on near the sensor: it
// then stays put in the body, and the next window agrees) as a wrong bias, which misses window
// after window. Two in a row: the gyro (its bias estimate) is what is wrong. Only while aligned,
// and only on a field the compass chain calls good (`field_usable`).
bool Ahrs::gyro_disagrees_with_field(const Eigen::Vector3d& field_G, const Eigen::Vector3d& rate_rad_s, double dt_s,
                                     bool field_usable) {
  if (!field_usable || !attitude_aligned_) {
    rotation_window_s_ = -1.0;  // start a new window at the next good sample
    field_windows_missed_ = 0;
    return false;
  }
  if (rotation_window_s_ < 0.0) {
    rotation_window_s_ = 0.0;
    window_rotation_ = Eigen::Quaterniond::Identity();
    window_first_G_.setZero();
    window_second_G_.setZero();
  } else {
    ahrs::rotate_body(window_rotation_, rate_rad_s * dt_s);
    rotation_window_s_ += dt_s;
  }
  (rotation_window_s_ < 0.5 * kFieldRotationWindow_s ? window_first_G_ : window_second_G_) += window_rotation_ * field_G;
  if (rotation_window_s_ < kFieldRotationWindow_s) return false;
  const double miss = std::acos(std::clamp(window_first_G_.normalized().dot(window_second_G_.normalized()), -1.0, 1.0));
  const double turned = Eigen::AngleAxisd(window_rotation_).angle();
  rotation_window_s_ = -1.0;
  const bool missed = miss > kFieldRotationTolerance_rad + kFieldRotationHardIronShare * turned;
  field_windows_missed_ = missed ? field_windows_missed_ + 1 : 0;
  return field_windows_missed_ >= kFieldWindowsMissedToRealign;
}

void Ahrs::field_drift_update(const Eigen::Vector3d& field_G, const Eigen::Vector3d& rate_rad_s, double dt_s,
                              bool field_usable, bool calibrated) {
  DriftSums& w = drift_;
  if (!field_usable) {
    w.t_s = -1.0;  // start a new window at the next good sample
    refused_drift_sigma_rad_s_ = -1.0;
    return;
  }
  if (w.t_s < 0.0) {
    w = DriftSums{};
    w.t_s = 0.0;
  } else {
    ahrs::rotate_body(w.rotation, rate_rad_s * dt_s);
    w.theta_rad += rate_rad_s * dt_s;
    w.excursion_rad = std::max(w.excursion_rad, w.theta_rad.norm());
    w.t_s += dt_s;
  }
  const Eigen::Vector3d c = w.rotation * field_G;
  // The least-squares slope of c, the integral of a rate, weighs the rate at t by t (T - t).
  const double weight = w.t_s * std::max(0.0, kFieldDriftWindow_s - w.t_s);
  w.bias_weighted += weight * mekf_.bias();
  w.bias_weight += weight;
  w.n += 1.0;
  w.st += w.t_s;
  w.stt += w.t_s * w.t_s;
  w.sc += c;
  w.stc += w.t_s * c;
  w.scc += c.squaredNorm();
  w.stheta += w.theta_rad;
  w.sttheta += w.t_s * w.theta_rad;
  if (w.t_s < kFieldDriftWindow_s) return;

  const double iron_share = calibrated ? kFieldDriftIronShare : kFieldDriftUncalibratedIronShare;
  const double floor_rad_s = calibrated ? kFieldDriftFloor_rad_s : kFieldDriftUncalibratedFloor_rad_s;
  if (w.excursion_rad > kFieldDriftMaxExcursion_rad) {  // hand-held or aerobatic: no measurement worth having
    w.t_s = -1.0;
    refused_drift_sigma_rad_s_ = -1.0;
    return;
  }
  w.t_s = -1.0;
  const double den = w.n * w.stt - w.st * w.st;  // n * sum (t - mean t)^2
  const double field_G_mean = (w.sc / w.n).norm();
  if (w.n < 10.0 || den <= 0.0 || field_G_mean < 1e-6) return;
  const Eigen::Vector3d slope_G_s = (w.n * w.stc - w.st * w.sc) / den;
  const Eigen::Vector3d intercept_G = (w.sc - slope_G_s * w.st) / w.n;
  const double residual_G2 = std::max(0.0, w.scc - intercept_G.dot(w.sc) - slope_G_s.dot(w.stc));
  const double slope_var_G2_s2 = residual_G2 / (3.0 * (w.n - 2.0)) * w.n / den;
  const Eigen::Vector3d rotation_slope_rad_s = (w.n * w.sttheta - w.st * w.stheta) / den;
  // Iron turns with the body: to first order its share of the rotation's slope, to second order
  // (a rotation that does not come back) half the excursion squared over the window.
  const double iron_rad_s =
      iron_share * (rotation_slope_rad_s.norm() + 0.5 * w.excursion_rad * w.excursion_rad / kFieldDriftWindow_s);
  // The gyro's own scale and axis errors carry the field back wrong in proportion to the rotation
  // (its excursion: a rocking that comes back cancels, and vibration is no rotation at all).
  const double scale_rad_s = kFieldDriftGyroScaleShare * w.excursion_rad / kFieldDriftWindow_s;
  // The gyro's own noise carries the field back along a random walk, whose least-squares slope over
  // T has variance 6 q / (5 T) (q the noise density squared); its residuals are correlated, so the
  // window's scatter does not show it.
  const double walk_rad_s = deg_to_rad(config_.gyro_noise_dps_rt_Hz) * std::sqrt(6.0 / (5.0 * kFieldDriftWindow_s));
  const double sigma_rad_s =
      std::sqrt(slope_var_G2_s2 / (field_G_mean * field_G_mean) + iron_rad_s * iron_rad_s + scale_rad_s * scale_rad_s +
                walk_rad_s * walk_rad_s + floor_rad_s * floor_rad_s);
  // Into the body frame of now (the window's sums are in the frame of its start).
  const Eigen::Quaterniond to_now = w.rotation.conjugate();
  const Eigen::Vector3d unit_field = (to_now * (w.sc / w.n)).normalized();
  // The drift is the bias error against the estimate the window was carried back with, which
  // moves while aligning: referred to the estimate of now.
  const Eigen::Vector3d window_bias = w.bias_weight > 0.0 ? Eigen::Vector3d(w.bias_weighted / w.bias_weight) : mekf_.bias();
  const Eigen::Vector3d drift_rad_s = to_now * slope_G_s / field_G_mean + (window_bias - mekf_.bias()).cross(unit_field);
  bool accepted = mekf_.update_bias_from_field_drift(unit_field, drift_rad_s, sigma_rad_s, kFieldDriftChi2Gate);
  if (!accepted && refused_drift_sigma_rad_s_ > 0.0) {
    // Refused twice, and both windows drift alike: not a step in the field (after a step the next
    // window stays put) but a bias the filter is sure of and wrong about -- learned from an
    // acceleration it took for gravity. Its bias variance is raised to what the drift says, and
    // the measurement used.
    const double agree = std::hypot(sigma_rad_s, refused_drift_sigma_rad_s_);
    if ((drift_rad_s - refused_drift_rad_s_).norm() < 3.0 * agree) {
      mekf_.inflate_bias(drift_rad_s.norm());
      accepted = mekf_.update_bias_from_field_drift(unit_field, drift_rad_s, sigma_rad_s, kFieldDriftChi2Gate);
      if (accepted) ++counters_.field_drift_reopened;
    }
  }
  if (accepted) {
    ++counters_.field_drift_updates;
    refused_drift_sigma_rad_s_ = -1.0;
  } else {
    ++counters_.field_drift_refused;
    refused_drift_rad_s_ = drift_rad_s;
    refused_drift_sigma_rad_s_ = sigma_rad_s;
  }
}

void Ahrs::process(AttitudeSolution& s) {
  if (!s.gyro_present) {
    s.heading_mode = s.heading_valid ? HeadingMode::kMagnetic : HeadingMode::kNone;
    return;
  }
  if ((s.flags & flag::kGyroFaults) != 0 || !s.gyro_dps.allFinite()) {
    // No rate to integrate: the compass-only solution stands, and the filter starts over.
    ++counters_.gyro_fault_samples;
    started_ = false;
    fallback(s);
    return;
  }
  if (s.flags & flag::kNoSample) {
    // A stale sample is not integrated; a gap longer than max_gap_s loses the attitude.
    if (started_ && to_seconds(s.time_ns - last_time_ns_) > gap_limit_s()) {
      ++counters_.gaps;
      started_ = false;
    }
    fallback(s);
    return;
  }
  const double dt_s = to_seconds(s.time_ns - last_time_ns_);
  if (started_ && dt_s > 0.0) learn_sample_period(dt_s);
  if (!started_ || dt_s <= 0.0 || dt_s > gap_limit_s()) {
    if (started_ && dt_s > gap_limit_s()) ++counters_.gaps;
    restart(s);
    fallback(s);
    return;
  }
  last_time_ns_ = s.time_ns;

  // Gravity reference: the specific force, less the centripetal acceleration w x v when the
  // airspeed is known, weighted by how close |f| stays to 1 g and (without airspeed) by how little
  // the aircraft turns.
  const Eigen::Vector3d gyro_rad_s = s.gyro_dps * kRadPerDeg;
  const Eigen::Vector3d rate = gyro_rad_s - bias_rad_s();
  // While aligning, the compass-only solution is published, and its tilt is the accelerometer's
  // about 0.2 s late (its low-pass stages) and blind to a coordinated roll: a sensor picked up and
  // tilted at 30 deg/s was published valid 8-16 deg off before any gate saw it (independently
  // generated hand-held motion, tests/independent_flight --plan bench), and a roll-in passes for
  // its first 0.5 s. The gyro sees the motion at once, whatever its unknown bias: its rate over
  // 0.05 s against its rate while last still (over 2 s, not updated while moving -- it would take
  // the motion in and see motion for seconds after it). Beyond kAligningMotion_dps the fallback is
  // invalid, held as for a turn. A rate that has stayed steady for kGyroSteady_s (a start-up in
  // motion, a steady turn) becomes the new "still": the turn gates judge a steady turn.
  if (!gyro_lp_started_) {
    gyro_fast_lp_rad_s_ = gyro_still_lp_rad_s_ = gyro_steady_lp_rad_s_ = gyro_rad_s;
    gyro_lp_started_ = true;
  }
  const double motion_rad_s = deg_to_rad(kAligningMotion_dps);
  gyro_fast_lp_rad_s_ += lowpass_alpha(dt_s, kGyroFastTau_s) * (gyro_rad_s - gyro_fast_lp_rad_s_);
  gyro_steady_lp_rad_s_ += lowpass_alpha(dt_s, kGyroStillTau_s) * (gyro_rad_s - gyro_steady_lp_rad_s_);
  gyro_steady_s_ = (gyro_fast_lp_rad_s_ - gyro_steady_lp_rad_s_).norm() > motion_rad_s ? 0.0 : gyro_steady_s_ + dt_s;
  const bool gyro_moving = (gyro_fast_lp_rad_s_ - gyro_still_lp_rad_s_).norm() > motion_rad_s;
  if (!gyro_moving) {
    gyro_still_lp_rad_s_ += lowpass_alpha(dt_s, kGyroStillTau_s) * (gyro_rad_s - gyro_still_lp_rad_s_);
  } else if (gyro_steady_s_ >= kGyroSteady_s) {
    gyro_still_lp_rad_s_ = gyro_steady_lp_rad_s_;
  }
  const bool moving_while_aligning = !attitude_aligned_ && gyro_moving;
  const double motion_now_rad_s = (gyro_fast_lp_rad_s_ - gyro_still_lp_rad_s_).norm();
  const bool hand_motion = motion_now_rad_s > deg_to_rad(attitude_aligned_ ? kAlignedHandledMotion_dps : kAligningHandledMotion_dps);
  const Eigen::Quaterniond q_before = attitude();
  const Eigen::Vector3d predicted_down = ahrs::down_in_body(q_before);
  // The true airspeed: the bus's while fresh, else the configured one (0: none).
  double airspeed_m_s = config_.airspeed_kt * kMsPerKt;
  double bus_airspeed_m_s = 0.0;
  if (airspeed_ != nullptr && airspeed_->latest_m_s(bus_airspeed_m_s)) airspeed_m_s = bus_airspeed_m_s;
  const bool have_airspeed = airspeed_m_s > 0.0 && attitude_aligned_;
  Eigen::Vector3d f_g = s.acc_g;
  // The centripetal acceleration of the turn, w_turn x v: only the rate about the vertical curves
  // the flight path for long, and over 1 s (raw_turn_lp_rad_s_). A gust's roll and pitch rates
  // rock the body about the path, and its yaw swings the nose: with the whole rate, each sample,
  // light turbulence put 0.09 g of centripetal acceleration that was not there into gravity
  // (measured: 2.8 deg of attitude and 34 deg of uncalibrated heading off, valid).
  if (have_airspeed) {
    const Eigen::Vector3d v_body(airspeed_m_s, 0.0, 0.0);
    // The gyro's rate low-passed, its bias taken out now: the correction moves with the bias
    // estimate at once, as the bias term below says it does (low-passed after the bias was taken
    // out, it lagged the estimate, and an uncalibrated MEMS gyro's vertical bias of 0.3 deg/s
    // put the bank 3 deg off before a turn at 120 kt).
    const double turn_about_vertical_rad_s = raw_turn_lp_rad_s_ - predicted_down.dot(bias_rad_s());
    const Eigen::Vector3d turn_rad_s = predicted_down * turn_about_vertical_rad_s;
    f_g -= turn_rad_s.cross(v_body) / kStandardGravity_m_s2;
  }
  const bool acc_usable = (s.flags & flag::kAccFaults) == 0 && f_g.allFinite() && f_g.norm() > 0.1;
  if (acc_usable) {
    acc_norm_lp_g_ += lowpass_alpha(dt_s, kAccNormTau_s) * (f_g.norm() - acc_norm_lp_g_);
    acc_lp_g_ += lowpass_alpha(dt_s, kAccVectorTau_s) * (f_g - acc_lp_g_);
    // The norm of the filtered vector: the norm of each vibrating sample is rectified upwards
    // (0.15 g across the vertical reads as 1.006 g).
    acc_norm_slow_g_ += lowpass_alpha(dt_s, kAccNormSlowTau_s) * (acc_lp_g_.norm() - acc_norm_slow_g_);
  }
  turn_rate_lp_rad_s_ += lowpass_alpha(dt_s, kTurnRateTau_s) * (predicted_down.dot(rate) - turn_rate_lp_rad_s_);
  raw_turn_lp_rad_s_ += lowpass_alpha(dt_s, kTurnRateTau_s) * (predicted_down.dot(gyro_rad_s) - raw_turn_lp_rad_s_);
  // The 10 s turn means judge a gentle turn held (below the compass chain's turn gate). A hand's
  // motion is not one: turning the sensor 90 deg left both means above the 0.5 deg/s of a
  // confirmed turn for ~30 s after it, and the compass solution at rest after it invalid,
  // gravity kept out and the filter never aligned (hand-held flights: rests with every gate quiet
  // invalid throughout); aligned, gravity kept out of the rests between motions let the tilt and
  // the free heading drift to 2.6 and 6.5 deg off, valid. They skip motion beyond
  // kAligningHandledMotion_dps / kAlignedHandledMotion_dps. (Skipping all of the 3 deg/s motion,
  // light turbulence's gusts left the means blind to a 0.5 deg/s turn: aligned in it, valid and
  // 3.4 deg off.)
  if (!hand_motion) {
    sustained_turn_lp_rad_s_ += lowpass_alpha(dt_s, kSustainedTurnTau_s) * (predicted_down.dot(rate) - sustained_turn_lp_rad_s_);
  }
  if (std::isfinite(s.heading_rate_deg_s) && !hand_motion) {
    // A mean over the time seen until the low-pass's own time constant has passed: a turn flown
    // from start-up shows within a second or two, not only as the low-pass climbs.
    compass_turn_s_ += dt_s;
    compass_turn_lp_deg_s_ += lowpass_alpha(dt_s, std::min(compass_turn_s_, kSustainedTurnTau_s)) *
                              (s.heading_rate_deg_s - compass_turn_lp_deg_s_);
  }
  const Eigen::Vector3d horizontal_rate = rate - predicted_down * predicted_down.dot(rate);
  tilt_rate_lp_rad_s_ += lowpass_alpha(dt_s, kTiltRateTau_s) * (horizontal_rate - tilt_rate_lp_rad_s_);
  const double w_norm = std::clamp(1.0 - std::abs(acc_norm_lp_g_ - 1.0) / config_.accel_tolerance_g, 0.0, 1.0);
  // The field measures the gyro bias (field_drift_update) through the MEKF: calibrated from
  // start-up, uncalibrated once aligned (with the whole rotation as its allowance for iron) -- so
  // only a calibrated field narrows the aligning turn tolerance below.
  const bool calibrated = (s.flags & flag::kUncalibrated) == 0;
  const bool field_drift_on = config_.filter == AhrsFilterKind::kMekf;
  const bool field_measures_bias = field_drift_on && calibrated;
  // Until the slaving (or the field drift) has measured the bias about the vertical, a rate the
  // bias could explain is not a turn (else an unknown bias would keep the heading from ever being
  // slaved, and the filter from ever aligning).
  const ahrs::MekfFilter::Matrix6& covariance = mekf_.covariance();  // used only before this sample's update
  // sigma about the vertical of the MEKF's angle (top left) or bias (bottom right) block
  auto vertical_sigma = [&](const Eigen::Matrix3d& block) {
    return std::sqrt(std::max(0.0, predicted_down.dot(block * predicted_down)));
  };
  const double vertical_bias_sigma =
      config_.filter == AhrsFilterKind::kMekf ? vertical_sigma(covariance.bottomRightCorner<3, 3>())
                                              : (heading_aligned_ ? 0.0 : deg_to_rad(config_.gyro_bias_initial_dps));
  // Turning: from the gyro's rate about the vertical. While aligning the bias may not be known yet
  // and would read as a turn, so the tolerance is widened by three sigma of the vertical bias (the
  // MEKF's own when a calibrated magnetometer measures it -- within seconds, and a turn flown then
  // must not align the filter to "wings level": measured, a turn 20 s after start-up in light
  // turbulence was published valid 4.4 deg off; otherwise the turn-on sigma) and the compass
  // chain's turn gate must be quiet too.
  double w_turn = 1.0;
  bool turn_seen_while_aligning = false;
  double gyro_turn_dps = 0.0;       // the rate about the vertical over 10 s
  double confirmed_turn_dps = 0.0;  // ... as far as the compass agrees
  // Rolling into (or out of) a turn: the rate about the vertical builds up only with the bank,
  // seconds late, while the accelerometer already reads the bank as level. The roll rate says it
  // at once. (Pitching -- a pull-up -- is an acceleration too.) Only aligned: while aligning the
  // averaged accelerometer is the only vertical there is.
  const double w_tilt_rate =
      attitude_aligned_ ? std::clamp(1.0 - tilt_rate_lp_rad_s_.norm() / deg_to_rad(kTiltRateTolerance_dps), 0.0, 1.0)
                        : 1.0;
  if (have_airspeed) {
    // The airspeed explains a steady turn, not a changing one: rolling in or out (the roll rate),
    // and the turn rate moving away from its 10 s mean (a turn starting or ending, gust yaw) --
    // there the 1 s rate of the correction lags or leads the path.
    const double unsteady_rad_s = std::abs(turn_rate_lp_rad_s_ - sustained_turn_lp_rad_s_);
    w_turn = w_tilt_rate *
             std::clamp(1.0 - unsteady_rad_s / deg_to_rad(config_.turn_rate_tolerance_deg_s), 0.0, 1.0);
  } else {
    const double initial_rad_s = deg_to_rad(config_.gyro_bias_initial_dps);
    const double aligning_sigma_rad_s =
        field_measures_bias
            ? std::clamp(vertical_bias_sigma, std::min(kAligningTurnSigmaFloor_rad_s, initial_rad_s), initial_rad_s)
            : initial_rad_s;
    const double tolerance_rad_s =
        deg_to_rad(config_.turn_rate_tolerance_deg_s) + (attitude_aligned_ ? 0.0 : 3.0 * aligning_sigma_rad_s);
    w_turn = std::clamp(1.0 - std::abs(turn_rate_lp_rad_s_) / tolerance_rad_s, 0.0, 1.0);
    // ... nor a steady excess of |f|: in a steady bank the compass heading's rate can dip under the
    // turn gate (its tilt error swings with the heading), and |f| = 1/cos(bank) stays up -- where
    // turbulence's gusts average out (a 10 s mean: light turbulence leaves ~0.005 g).
    if (!attitude_aligned_ && ((s.flags & flag::kTurnGate) != 0 || std::abs(acc_norm_slow_g_ - 1.0) > kAlignSteadyExcess_g)) {
      w_turn = 0.0;
    }
    w_turn *= w_tilt_rate;
    // A gentle turn held: the centripetal acceleration is V * rate, and at 160 kt 1 deg/s banks
    // 8.3 deg, which the accelerometer reads as level -- accepted at the 1 s tolerance's partial
    // weight for two minutes it pulled the bank 10 deg off (measured). Over 10 s gust yaw averages
    // out and a turn does not: the weight falls to 0 at 0.6 deg/s plus three sigma of the
    // vertical bias (aligned; lower, the gyro's own drift without gravity for minutes costs more
    // than the half-weighted centripetal error of a 0.5 deg/s turn) ...
    // Both the gyro and the compass must say it, the same way: a bias the filter got wrong turns
    // the gyro's vertical rate and not the compass (taken for a turn it kept gravity out while the
    // attitude ran away: measured, 32 deg), and turbulence's noise on the compass heading does
    // not turn the gyro.
    gyro_turn_dps = rad_to_deg(sustained_turn_lp_rad_s_);
    confirmed_turn_dps =
        compass_turn_lp_deg_s_ * gyro_turn_dps > 0.0 ? std::min(std::abs(compass_turn_lp_deg_s_), std::abs(gyro_turn_dps)) : 0.0;
    if (attitude_aligned_) {
      w_turn *= std::clamp(1.0 - confirmed_turn_dps / (kSustainedTurnTolerance_dps + 3.0 * rad_to_deg(vertical_bias_sigma)),
                           0.0, 1.0);
    } else if (confirmed_turn_dps > kConfirmedTurn_dps) {
      // ... and while aligning (the bias unknown) a turn both confirm is a turn, whatever the
      // gyro's unknown bias. Aligned in a 1.5 deg/s turn the filter took the bank for level
      // and the turn for a bias: valid and 22 deg off (measured). The compass-only solution
      // published meanwhile is invalid too (below): its own turn gate does not see a turn this
      // gentle at a high dip, and it was published valid with the bank 4.7 deg off.
      w_turn = 0.0;
      turn_seen_while_aligning = true;
    }
  }

  aligning_turn_hold_s_ = turn_seen_while_aligning || moving_while_aligning ? hold_time_s_ : std::max(0.0, aligning_turn_hold_s_ - dt_s);

  // A turn without an airspeed: its centripetal acceleration tilts the accelerometer's vertical
  // across the flight path by up to atan(rate x V_max / g), whatever the turn's speed. Along that
  // one direction gravity is no reference once that could exceed the tolerance (1 deg); along the
  // path (pitch) it still is. Measured on 600 s turns at 60-160 kt, MEMS, dip 65 deg: at
  // 0.5 deg/s gravity at the 1 s rule's part weight levelled the bank (2.0-5.1 deg off, valid) and
  // taught the bias wrong; now 0.5-1.1 deg. MEKF only: the rate must exceed three sigma of the
  // vertical bias, and the complementary filter has no sigma (an unlearnt bias would read as a
  // turn, keep the slaving off, and so never be learnt).
  double lateral_weight = 1.0;
  if (!have_airspeed && attitude_aligned_ && config_.filter == AhrsFilterKind::kMekf) {
    // The turn over 10 s (gust yaw averages out) and, once it ends, over 1 s (a rolled-out turn
    // leaves no centripetal acceleration, and its 10 s mean takes half a minute to decay).
    const double turn_now_rad_s = turn_rate_lp_rad_s_ * sustained_turn_lp_rad_s_ > 0.0
                                      ? std::min(std::abs(turn_rate_lp_rad_s_), 2.0 * std::abs(sustained_turn_lp_rad_s_))
                                      : 0.0;
    // The rate at which a turn at max_airspeed_kt tilts the vertical by the tolerance.
    const double tolerance_rate_rad_s =
        std::tan(kLateralTiltTolerance_rad) * kStandardGravity_m_s2 / (config_.max_airspeed_kt * kMsPerKt);
    const double turn_excess_rad_s = std::max(0.0, turn_now_rad_s - 3.0 * vertical_bias_sigma);
    const double centripetal_tilt_rad = std::atan(turn_excess_rad_s * config_.max_airspeed_kt * kMsPerKt / kStandardGravity_m_s2);
    // A bias the filter got wrong turns the gyro and not the compass: a lateral turn the compass
    // has not confirmed within 30 s is not one (measured: gusty uncalibrated MEMS cruise, the
    // vertical bias 0.6 deg/s off, lateral gravity kept out and the roll ran to 11 deg). Not
    // required at once: rolling in from north at a high dip the compass first turns the other way
    // (the northerly turning error; 12 s at dip 65 deg and 0.5 deg/s).
    const bool compass_agrees = compass_turn_lp_deg_s_ * gyro_turn_dps > 0.0 &&
                                std::abs(compass_turn_lp_deg_s_) >= kCompassAgreeShare * std::abs(gyro_turn_dps);
    // Judged on the 10 s rate alone: the 1 s rate crosses zero in gusts and would restart it.
    const bool lateral_turn = std::abs(sustained_turn_lp_rad_s_) > 3.0 * vertical_bias_sigma + tolerance_rate_rad_s;
    unconfirmed_turn_s_ = lateral_turn && !compass_agrees ? unconfirmed_turn_s_ + dt_s : 0.0;
    if (unconfirmed_turn_s_ <= kUnconfirmedTurnLimit_s) {
      lateral_weight = std::clamp(1.0 - centripetal_tilt_rad / kLateralTiltTolerance_rad, 0.0, 1.0);
    }
  }
  ahrs::FilterInput in;
  if (lateral_weight < 1.0) {
    const Eigen::Vector3d lateral = predicted_down.cross(Eigen::Vector3d::UnitX());
    if (lateral.norm() > 0.1) {
      in.lateral_axis_body = lateral.normalized();
      in.lateral_weight = lateral_weight;
    }
  }
  in.gyro_rad_s = gyro_rad_s;
  in.dt_s = dt_s;
  in.gravity_weight = acc_usable ? w_norm * w_turn : 0.0;
  if (acc_usable) in.down_body = -acc_lp_g_.normalized();
  if (have_airspeed && acc_usable) {
    in.velocity_over_g_s = Eigen::Vector3d(airspeed_m_s / kStandardGravity_m_s2, 0.0, 0.0);
    in.corrected_force_g = acc_lp_g_.norm();
    // The correction used P (w_lp - b), P = d d^T: the observation depends on the vertical bias,
    // H_b = -[v' x] P / |f| (libraries/attitude_filters).
    in.corrected_rate_projection = predicted_down * predicted_down.transpose();
  }
  bool gravity_rejected = false;
  if (attitude_aligned_ && in.gravity_weight > 0.0) {
    const double tilt_sigma = config_.filter == AhrsFilterKind::kMekf ? mekf_.tilt_sigma_rad() : 0.0;
    const double angle = std::acos(std::clamp(in.down_body.dot(predicted_down), -1.0, 1.0));
    if (angle > kGravityGate_rad + 3.0 * tilt_sigma) {
      gravity_rejected = true;
      gate_rejected_s_ += dt_s;
      ++counters_.gravity_rejected_samples;
      if (gate_rejected_s_ <= kGateRecovery_s || in.gravity_weight < 0.5) in.gravity_weight = 0.0;
    } else {
      gate_rejected_s_ = 0.0;
    }
  }

  // The gravity observation's own error, measured. In coordinated flight the accelerometer does
  // not see a roll: the lift stays along the body's z, so a gust that rocks the wings 2 deg leaves
  // the specific force on the body's z and the "vertical" rocks with the body. Turbulence's
  // upsets are then errors of the observation of their own size and about a second long -- ten
  // times the nominal noise density, and correlated -- and a filter that trusted the nominal
  // figure aligned in light turbulence with the bank 1.5 deg off, called itself sure of it, and
  // learnt a heading bias from the compass compensated with it (measured on independently
  // generated flights, tests/independent_flight: light turbulence and engine vibration at dip
  // -70 deg, attitude 3.1 deg and heading 24 deg off while valid; S-turns, 5.3 and 17.6 deg). The
  // innovation's scatter about its own 5 s
  // mean is the observation's variance (a filter error drifts and stays in the mean: counted as
  // noise, it made the filter ignore gravity, drift further and count that too); as noise
  // correlated over kGravityErrorCorrelation_s its density is sigma^2 * 2 tau. Never below the
  // nominal, never above kGravityNoiseMaxRatio times it. MEKF only (the complementary filter has
  // no sigma to be honest with, and its fixed gains are its tuning).
  if (in.gravity_weight > 0.0 && config_.filter == AhrsFilterKind::kMekf) {
    const Eigen::Vector3d d = in.down_body - predicted_down;
    Eigen::Vector3d innovation = d - predicted_down * predicted_down.dot(d);
    if (in.lateral_weight < 1.0) innovation -= (1.0 - in.lateral_weight) * innovation.dot(in.lateral_axis_body) * in.lateral_axis_body;
    const Eigen::Vector3d innovation_nav = q_before * innovation;
    const double a = lowpass_alpha(dt_s, kGravityInnovationTau_s);
    gravity_innovation_mean_nav_ += a * (innovation_nav - gravity_innovation_mean_nav_);
    gravity_innovation_lp_rad2_ += a * ((innovation_nav - gravity_innovation_mean_nav_).squaredNorm() - gravity_innovation_lp_rad2_);
    const double nominal_rad2_s = kGravityNoise_rad_rt_s * kGravityNoise_rad_rt_s;
    const double density_rad2_s = std::clamp(0.5 * gravity_innovation_lp_rad2_ * 2.0 * kGravityErrorCorrelation_s,
                                             nominal_rad2_s, kGravityNoiseMaxRatio * nominal_rad2_s);
    in.gravity_noise_share = nominal_rad2_s / density_rad2_s;
  }

  // Aligning on a linearisation that no longer holds: start again from the accelerometer.
  const bool lost_while_aligning = attitude_free_s_ > kAlignGravityGapLimit_s;
  if (!attitude_aligned_ && lost_while_aligning) {
    // Not one gravity update on the broken linearisation: wait for a good reference -- judged by
    // the compass chain's gates and |f|, not by this filter's own (lost) turn rate -- then restart.
    if (acc_usable && w_norm > 0.5 && (s.flags & (flag::kTurnGate | flag::kAccelGate)) == 0) {
      restart(s);
      fallback(s);
      return;
    }
    in.gravity_weight = 0.0;
  }
  // The gyro against the magnetometer: a bias the filter got wrong shows here.
  const bool magnetometer_ok = (s.flags & (flag::kMagFaults | flag::kMagDisturbance | flag::kBlackout)) == 0 &&
                               s.mag_cal_G.allFinite();
  if (gyro_disagrees_with_field(s.mag_cal_G, rate, dt_s, magnetometer_ok && s.mag_cal_G.norm() > 1e-9)) {
    ++counters_.gyro_field_disagreements;
    restart(s);
    fallback(s);
    return;
  }

  // The averaged accelerometer against the filter's level (aligned, no airspeed). Over 10 s gusts,
  // rocking and speed changes average down; a turn does not (its centripetal acceleration), so
  // a turn is left alone. Across the body's lateral axis 10 deg; along it 20 deg (a take-off
  // run's or a speed change's acceleration is along it). Beyond that the filter, not the
  // accelerometer, is what is wrong -- measured: aligned with the vertical bias 1.2 deg/s off
  // (uncalibrated MEMS, 190 mG of hard iron, a gusty cruise), gravity was kept out as a roll rate
  // and a turn, and the attitude ran to 32 deg off, valid. It starts again.
  if (acc_usable) {
    const Eigen::Vector3d down_nav = q_before * (-acc_lp_g_.normalized());
    gravity_nav_lp_ += lowpass_alpha(dt_s, kLevelCheckTau_s) * (down_nav - gravity_nav_lp_);
  }
  if (attitude_aligned_ && !have_airspeed && acc_usable && std::abs(acc_norm_slow_g_ - 1.0) < kLevelCheckNorm_g) {
    // A turn: one the compass confirms, or one no vertical bias the filter still allows for
    // explains (a steep turn's compass heading, compensated with the accelerometer's level, says
    // little).
    const bool turn_seen =
        confirmed_turn_dps > kConfirmedTurn_dps ||
        std::abs(gyro_turn_dps) > kConfirmedTurn_dps + 3.0 * rad_to_deg(vertical_bias_sigma);
    const Eigen::Vector3d lateral_nav = q_before * Eigen::Vector3d::UnitY();
    const Eigen::Vector3d forward_nav = q_before * Eigen::Vector3d::UnitX();
    const Eigen::Vector3d lateral_horizontal(lateral_nav.x(), lateral_nav.y(), 0.0);
    const Eigen::Vector3d forward_horizontal(forward_nav.x(), forward_nav.y(), 0.0);
    const bool off_lateral = lateral_horizontal.norm() > 0.5 && std::abs(gravity_nav_lp_.dot(lateral_horizontal.normalized())) >
                                                                    std::sin(kLevelCheckLateral_rad);
    const bool off_along = forward_horizontal.norm() > 0.5 && std::abs(gravity_nav_lp_.dot(forward_horizontal.normalized())) >
                                                                  std::sin(kLevelCheckAlong_rad);
    if (!turn_seen && (off_lateral || off_along)) {
      ++counters_.level_disagreements;
      restart(s);
      fallback(s);
      return;
    }
  }

  // Heading: slaved while the magnetometer is trustworthy -- no sensor fault, the compass chain's
  // magnetic checks quiet (disturbance, blackout) -- and the tilt it is compensated with is the
  // filter's, not the accelerometer's: so the compass chain's acceleration and turn gates (which
  // guard the accelerometer's tilt) are replaced by the AHRS's own: not turning, the gravity
  // reference good, both for the hold time. Free otherwise.
  const bool turning =
      std::abs(turn_rate_lp_rad_s_) > deg_to_rad(config_.turn_rate_tolerance_deg_s) + 3.0 * vertical_bias_sigma ||
      lateral_weight < 0.5;
  if (!magnetometer_ok || turning || !acc_usable || w_norm < 0.5 || gravity_rejected) {
    slaving_quiet_s_ = 0.0;
  } else {
    slaving_quiet_s_ += dt_s;
  }
  bool trusted = magnetometer_ok && slaving_quiet_s_ >= hold_time_s_;
  double heading_meas_rad = 0.0;
  const ahrs::Euler euler_before = ahrs::euler_from(q_before);
  // The first heading is snapped to a straight line fitted to the compass over the quiet time
  // before it, not to one sample: a MEMS compass at a high dip has 3 deg of heading noise per
  // sample. The line is of the compass against the gyro-carried heading (the aircraft's turning
  // meanwhile does not blur it), and its slope is the drift of an unknown vertical bias, which a
  // mean would lag (measured: a mean over 10 s put the snap 1.7 deg off at rest).
  const bool collecting_snap = attitude_aligned_ && !heading_aligned_ && slaving_quiet_s_ > 0.0;
  if (!collecting_snap) snap_line_.reset();
  if (trusted || collecting_snap) {
    const heading_math::Tilt tilt{euler_before.pitch_rad, euler_before.roll_rad};
    double heading_deg = heading_math::heading_deg(heading_math::horizontal_field(s.mag_cal_G, tilt));
    if (calibration_ != nullptr && calibration_->active().deviation.any()) {
      heading_deg = calibration_->active().deviation.corrected_deg(heading_deg);
    }
    heading_meas_rad = deg_to_rad(heading_deg);
    if (collecting_snap) {
      const double innovation_rad = ahrs::wrap_pi(heading_meas_rad - euler_before.heading_rad);
      // Changes taken across +-180 deg: the line is continuous.
      snap_line_.update(s.time_ns, Eigen::Matrix<double, 1, 1>(ahrs::wrap_pi(innovation_rad - snap_innovation_rad_)));
      snap_innovation_rad_ = innovation_rad;
    }
  }
  // The compass against the gyro-carried heading. After a turn (or any time free) the gyro has
  // carried the heading to within what its bias can have drifted (the MEKF's heading sigma); a
  // compass further off than that is not the heading -- uncorrected iron deviates it by heading
  // (measured: 137 mG of uncalibrated hard iron, 30 deg after a standard-rate turn, and slaving to
  // it pulled the bank 3.6 deg through the filter's correlations), or the field is disturbed
  // where the monitor cannot see it. It is not slaved to; uncalibrated, the heading is invalid
  // while it disagrees (the node knows now that the compass deviates and not by how much).
  if (trusted && attitude_aligned_ && heading_aligned_) {
    const double innovation_rad = ahrs::wrap_pi(heading_meas_rad - euler_before.heading_rad);
    if (!compass_disagree_started_) {
      compass_disagree_lp_rad_ = innovation_rad;
      compass_disagree_started_ = true;
    } else {
      compass_disagree_lp_rad_ += lowpass_alpha(dt_s, kCompassDisagreeTau_s) * (innovation_rad - compass_disagree_lp_rad_);
    }
    const double heading_sigma_rad =
        config_.filter == AhrsFilterKind::kMekf ? vertical_sigma(covariance.topLeftCorner<3, 3>()) : 0.0;
    const bool disagrees = std::abs(compass_disagree_lp_rad_) > kCompassDisagreeGate_rad + 3.0 * heading_sigma_rad;
    if (disagrees && !compass_disagrees_) ++counters_.compass_disagreements;
    compass_disagrees_ = disagrees;
    if (disagrees) trusted = false;
  } else if (!trusted) {
    compass_disagree_started_ = false;
    compass_disagrees_ = false;
  }
  const bool slaving = trusted && attitude_aligned_ && heading_aligned_;
  in.have_heading = slaving;
  in.heading_rad = heading_meas_rad;
  in.heading_field_body = s.mag_cal_G;
  filter_update(in);
  // Before the snap the heading is a nuisance: its sigma grows with the vertical bias's (2 deg/s
  // for a minute is 120 deg) and, carried as a small angle, breaks the linearisation that the
  // tilt and the bias depend on (measured: an alignment that took a minute in turbulence learnt a
  // vertical bias of -4.6 deg/s). It is held at its start-up sigma, its correlations forgotten.
  if (!heading_aligned_ && config_.filter == AhrsFilterKind::kMekf &&
      vertical_sigma(mekf_.covariance().topLeftCorner<3, 3>()) > kUnalignedHeadingSigma_rad) {
    mekf_.set_heading(ahrs::euler_from(mekf_.attitude()).heading_rad, kUnalignedHeadingSigma_rad);
  }
  const bool drift_field_usable =
      field_drift_on && (calibrated || attitude_aligned_) && magnetometer_ok && s.mag_cal_G.norm() > 1e-9;
  field_drift_update(s.mag_cal_G, rate, dt_s, drift_field_usable, calibrated);
  if (trusted && attitude_aligned_ && !heading_aligned_ && snap_line_.span_s() >= kSnapFitSpan_s) {
    snap_heading(ahrs::euler_from(attitude()).heading_rad + snap_innovation_rad_ + snap_line_.fitted_change_now()(0));
    heading_aligned_ = true;
  }
  if (in.gravity_weight > 0.5) aligned_s_ += dt_s;
  attitude_free_s_ = in.gravity_weight * in.lateral_weight > 0.05 ? 0.0 : attitude_free_s_ + dt_s;
  if (!attitude_aligned_ && aligned_s_ >= config_.align_time_s && filter_converged()) attitude_aligned_ = true;
  if (heading_aligned_) heading_free_s_ = trusted ? 0.0 : heading_free_s_ + dt_s;

  if (!attitude_aligned_) {
    fallback(s);
    return;
  }
  const ahrs::Euler e = ahrs::euler_from(attitude());
  s.pitch_deg = rad_to_deg(e.pitch_rad);
  s.roll_deg = rad_to_deg(e.roll_rad);
  s.heading_mag_deg = wrap_360(rad_to_deg(e.heading_rad));
  s.heading_true_deg = wrap_360(s.heading_mag_deg + s.declination_deg);
  // Euler kinematics: psi' = (q sin(phi) + r cos(phi)) / cos(theta).
  s.heading_rate_deg_s = rad_to_deg((rate.y() * std::sin(e.roll_rad) + rate.z() * std::cos(e.roll_rad)) / std::cos(e.pitch_rad));
  s.gyro_bias_dps = bias_rad_s() * kDegPerRad;
  s.heading_free_s = heading_free_s_;
  // The attitude is as good as the filter's own tilt sigma says, once the observation's noise is
  // measured (the adaptive gravity noise above): gusts and speed changes that keep gravity out
  // for minutes grow it, and a tilt carried that long by the gyro was 5.1 deg off and valid under
  // the 300 s limit alone (measured: the cruise profile's 0.15 g gusts and speed changes,
  // uncalibrated MEMS at 400 Hz; the sigma passes 1.5 deg near 3.8 deg of error, the worst valid
  // is now 3.7 deg). A standard-rate turn's stays below 0.7 deg.
  const bool tilt_unsure = tilt_sigma_deg() > config_.tilt_sigma_limit_deg;  // Mahony: NaN, never unsure
  s.attitude_valid = attitude_free_s_ <= config_.free_attitude_limit_s && !tilt_unsure;
  // Free, the heading is only as good as the gyro bias about the vertical the filter has learned:
  // its own heading sigma grows with that bias's uncertainty. A heading snapped in gusts and never
  // slaved (the bias about the vertical never measured) reached 5-15 deg of sigma while the
  // 180 s limit still called it valid -- and was 80 deg off (measured: light turbulence on the
  // cruise profile, uncalibrated MEMS). A calm standard-rate turn stays below 2.5 deg for 150 s.
  const bool free_unsure = heading_free_s_ > 0.0 && config_.filter == AhrsFilterKind::kMekf &&
                          rad_to_deg(vertical_sigma(mekf_.covariance().topLeftCorner<3, 3>())) > config_.heading_sigma_limit_deg;
  const bool free_too_long = heading_free_s_ > config_.free_heading_limit_s || free_unsure;
  // Once past a limit the heading stays invalid -- while free (its sigma can shrink through the
  // tilt's correlations without any heading measured: measured invalid at 23 deg off, then valid
  // again at 15 deg off ten seconds later) and, slaved again, until the slaving has brought it to
  // the compass (the compass's 1 s disagreement within 2 deg: a heading 25 deg off was published
  // valid the moment slaving resumed, measured).
  if (free_too_long && !heading_recovering_) ++counters_.free_limit_events;
  if (free_too_long) heading_recovering_ = true;
  if (heading_recovering_ && slaving && std::abs(compass_disagree_lp_rad_) < kHeadingRecovered_rad) {
    heading_recovering_ = false;
  }
  const bool deviating_compass = compass_disagrees_ && !calibrated;
  s.heading_valid = s.attitude_valid && heading_aligned_ && !heading_recovering_ && !deviating_compass &&
                    std::abs(s.pitch_deg) <= pitch_limit_deg_;
  s.heading_true_valid = s.heading_valid && (s.flags & flag::kNoPosition) == 0;
  s.flags |= flag::kAhrs;
  if (heading_aligned_ && heading_free_s_ > 0.0) s.flags |= flag::kHeadingFree;
  if (heading_recovering_) s.flags |= flag::kFreeLimit;
  s.heading_mode = !s.heading_valid ? HeadingMode::kNone : heading_free_s_ > 0.0 ? HeadingMode::kFree : HeadingMode::kSlaved;
}

}  // namespace strapdown
