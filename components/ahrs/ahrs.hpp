// ahrs: attitude and heading reference when a rate gyro is present. Attitude from the integrated
// gyro, corrected by the accelerometer only as far as it is a gravity reference; gyro bias
// estimated; heading gyro-stabilised and slaved to the tilt-compensated magnetic heading while the
// compass chain says the magnetometer is trustworthy (an HSI's slaved directional gyro), free on
// the gyro while it is not, invalid after free_heading_limit_s. Without a gyro the compass-only
// solution passes through untouched (heading_mode magnetic | none). README.md has the equations,
// the two filters measured and the choice.
#pragma once

#include <cstdint>

#include "interfaces/airspeed_port.hpp"
#include "interfaces/calibration.hpp"
#include "interfaces/messages.hpp"
#include "interfaces/queues.hpp"
#include "interfaces/runnable.hpp"
#include "libraries/attitude_filters/attitude_filters.hpp"
#include "libraries/node_config/node_config.hpp"
#include "libraries/slope_estimator/slope_estimator.hpp"

namespace strapdown {

class Ahrs final : public Runnable {
 public:
  struct Counters {
    std::uint32_t alignments = 0;         // (re)starts of the alignment: start-up, gyro fault, gap
    std::uint32_t gyro_fault_samples = 0;  // samples with a gyro flag (fallback to compass-only)
    std::uint32_t gaps = 0;               // gaps in the data longer than ahrs.max_gap_s
    std::uint32_t free_limit_events = 0;  // times the heading ran free past its limit
    std::uint32_t gravity_rejected_samples = 0;  // gravity directions refused by the innovation gate
    std::uint32_t gyro_field_disagreements = 0;  // the gyro turned the field elsewhere than measured: realigned
    std::uint32_t field_drift_updates = 0;       // MEKF bias updates from the field's rotation
    std::uint32_t field_drift_refused = 0;       // windows whose drift failed the gate (the field moved)
    std::uint32_t field_drift_reopened = 0;      // two alike in a row: the bias variance raised and used
    std::uint32_t compass_disagreements = 0;     // the compass left the gyro-carried heading: slaving refused
    std::uint32_t level_disagreements = 0;       // the averaged accelerometer 10 deg off the filter's level: realigned
  };

  // Its config: [ahrs], [attitude] (pitch limit), [monitor] (the hold before slaving again).
  // `calibration`: where the compass swing's deviation coefficients are read (the one the heading
  // computer uses), so the slaving measurement is corrected as the compass heading is; null: none.
  Ahrs(const AhrsConfig& ahrs, const AttitudeConfig& attitude, const MonitorConfig& monitor, SolutionQueue& in,
       SolutionQueue& out, const CalibrationSource* calibration = nullptr, AirspeedPort* airspeed = nullptr);
  void run(const FrameContext& frame) override;

  // One compass-chain solution in, the AHRS solution out (used by run, tests and tools).
  void process(AttitudeSolution& solution);

  const Counters& counters() const { return counters_; }
  bool attitude_aligned() const { return attitude_aligned_; }
  bool heading_aligned() const { return heading_aligned_; }
  // The MEKF's 1-sigma tilt uncertainty, deg (the Mahony filter has none: NaN).
  double tilt_sigma_deg() const;

 private:
  void restart(const AttitudeSolution& s);
  void fallback(AttitudeSolution& s) const;  // the compass-only solution, marked as such
  void learn_sample_period(double dt_s);
  double gap_limit_s() const;  // max_gap_s, or 2.5 sample periods if longer
  Eigen::Quaterniond attitude() const;
  Eigen::Vector3d bias_rad_s() const;
  void filter_update(const ahrs::FilterInput& in);
  void snap_heading(double heading_rad);
  bool filter_converged() const;
  // The gyro/field consistency window (process() has the why): true when the filter must realign.
  bool gyro_disagrees_with_field(const Eigen::Vector3d& field_G, const Eigen::Vector3d& rate_rad_s, double dt_s,
                                 bool field_usable);
  // The gyro bias observed through the field's rotation (process() and README.md have the why):
  // one least-squares window of the field carried back by the gyro, then an MEKF update.
  // `field_usable`: the MEKF, a calibrated magnetometer, and the compass chain's field good.
  void field_drift_update(const Eigen::Vector3d& field_G, const Eigen::Vector3d& rate_rad_s, double dt_s,
                          bool field_usable, bool calibrated);

  const CalibrationSource* calibration_;
  AirspeedPort* airspeed_;  // the bus's true airspeed while fresh (wins over config_.airspeed_kt); may be null
  SolutionQueue& in_;
  SolutionQueue& out_;
  AhrsConfig config_;
  double pitch_limit_deg_;
  double hold_time_s_;               // monitor.hold_time_s: quiet this long before slaving again

  ahrs::MahonyFilter mahony_;
  ahrs::MekfFilter mekf_;

  bool started_ = false;
  TimeNs last_time_ns_ = 0;
  double sample_period_s_ = -1.0;  // the usual step between samples, learnt; < 0: none yet
  Eigen::Vector3d acc_lp_g_{0, 0, -1};  // low-passed specific force (the gravity direction)
  double acc_norm_lp_g_ = 1.0;       // low-passed |f|: vibration must not move the weight
  double acc_norm_slow_g_ = 1.0;     // |f| over ~10 s: a bank held while aligning (kept across restarts)
  double rotation_window_s_ = -1.0;      // time into the gyro/field window; < 0: none open
  int field_windows_missed_ = 0;         // consecutive windows where the gyro and the field disagreed
  Eigen::Quaterniond window_rotation_ = Eigen::Quaterniond::Identity();  // gyro rotation over it
  Eigen::Vector3d window_first_G_{0, 0, 0};   // sum of the field carried back, first half
  Eigen::Vector3d window_second_G_{0, 0, 0};  // and second half
  // The field-drift window: running sums for the least-squares slope of the field carried back
  // (c, gauss) and of the gyro's rotation vector (theta, rad) against time t (s) since its start.
  struct DriftSums {
    double t_s = -1.0;  // time into the window; < 0: none open
    Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
    Eigen::Vector3d theta_rad{0, 0, 0};
    double excursion_rad = 0.0;  // the furthest |theta| from the window's start
    double n = 0, st = 0, stt = 0, scc = 0;
    Eigen::Vector3d sc{0, 0, 0}, stc{0, 0, 0}, stheta{0, 0, 0}, sttheta{0, 0, 0};
    // The bias estimate over the window, weighted as the slope weighs the rate it integrates.
    Eigen::Vector3d bias_weighted{0, 0, 0};
    double bias_weight = 0.0;
  };
  DriftSums drift_{};
  Eigen::Vector3d refused_drift_rad_s_{0, 0, 0};  // the last window's drift, when the gate refused it
  double refused_drift_sigma_rad_s_ = -1.0;      // its sigma; < 0: the last window was not refused
  double raw_turn_lp_rad_s_ = 0.0;  // the gyro's own rate about the vertical (bias in), over 1 s
  double turn_rate_lp_rad_s_ = 0.0;  // low-passed rate about the vertical: turns, not gust yaw
  Eigen::Vector3d tilt_rate_lp_rad_s_{0, 0, 0};  // low-passed rate across the vertical: rolling, pitching
  double sustained_turn_lp_rad_s_ = 0.0;  // the rate about the vertical over 10 s: a gentle turn, not gust yaw
  double unconfirmed_turn_s_ = 0.0;  // the gyro says a lateral-tilting turn, the compass does not (yet)
  double compass_turn_lp_deg_s_ = 0.0;    // the compass chain's heading rate over 10 s (while aligning)
  double compass_turn_s_ = 0.0;           // time the compass heading rate has been seen (its mean's start)
  double aligning_turn_hold_s_ = 0.0;     // > 0: a turn or motion seen while aligning, the fallback invalid
  // The gyro's raw rate (bias in) over 0.05 s, over 2 s while last still, and over 2 s always;
  // the fast rate away from the still one is the body moving, whatever the unknown bias. Not reset
  // by a restart: they describe the gyro, not the filter.
  Eigen::Vector3d gyro_fast_lp_rad_s_{0, 0, 0};
  Eigen::Vector3d gyro_still_lp_rad_s_{0, 0, 0};
  Eigen::Vector3d gyro_steady_lp_rad_s_{0, 0, 0};
  double gyro_steady_s_ = 0.0;  // time the fast rate has stayed near the 2 s one
  bool gyro_lp_started_ = false;
  Eigen::Vector3d gravity_nav_lp_{0, 0, 1};  // the accelerometer's down in the filter's NED, over 10 s
  double aligned_s_ = 0.0;           // gravity-aided time since the last (re)start
  Eigen::Vector3d gravity_innovation_mean_nav_{0, 0, 0};  // the gravity innovation (nav frame), over 5 s
  double gravity_innovation_lp_rad2_ = 0.0;  // its mean square scatter about that mean, over 5 s
  bool attitude_aligned_ = false;
  bool heading_aligned_ = false;
  double heading_free_s_ = 0.0;
  double attitude_free_s_ = 0.0;     // time without a usable gravity reference
  double gate_rejected_s_ = 0.0;
  double slaving_quiet_s_ = 0.0;     // time the slaving conditions have held without a break
  // The line of compass - gyro-carried heading against time over the aligned quiet time before the
  // heading's snap (weighted over the hold time), and that difference at the newest sample, rad.
  SlopeEstimator<1> snap_line_;
  double snap_innovation_rad_ = 0.0;
  double compass_disagree_lp_rad_ = 0.0;  // compass heading - filter heading, low-passed, while trusted
  bool compass_disagree_started_ = false;  // the low-pass has a first sample since it was last trusted
  bool compass_disagrees_ = false;
  bool heading_recovering_ = false;  // past a free limit: invalid (free, then until slaving has brought it to the compass)
  Counters counters_{};
};

}  // namespace strapdown
