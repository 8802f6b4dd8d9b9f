// motion_gates: the one rule for "the tilt reference can be trusted now", used by everyone who
// needs it -- accel_monitor raises kAccelGate / kTurnGate where a gate is not quiet,
// geomagnetic_monitor judges the measured dip only while both are quiet, and calibration over
// CAN starts only at rest (both quiet, no gate or fault flag up). The thresholds are the
// [monitor] section's.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "interfaces/flags.hpp"
#include "interfaces/messages.hpp"
#include "libraries/node_config/node_config.hpp"

namespace strapdown {

class MotionGates {
 public:
  explicit MotionGates(const MonitorConfig& monitor)
      : accel_threshold_g_(monitor.accel_threshold_g),
        turn_rate_threshold_deg_s_(monitor.turn_rate_threshold_deg_s),
        dip_rate_threshold_deg_s_(monitor.dip_rate_threshold_deg_s) {}

  // | |f| - 1 g | within accel_threshold_g (not finite: not quiet).
  bool accel_quiet(const Eigen::Vector3d& acc_g) const {
    return acc_g.allFinite() && std::abs(acc_g.norm() - 1.0) <= accel_threshold_g_;
  }
  // |heading rate| within turn_rate_threshold_deg_s (not finite: not quiet).
  bool turn_quiet(double heading_rate_deg_s) const { return heading_rate_quiet(heading_rate_deg_s, 0.0); }
  // The full turn gate: heading rate and dip rate both within their thresholds, and both known
  // (a rate not known yet is not a quiet rate; not finite: not quiet).
  bool turn_quiet(double heading_rate_deg_s, double dip_rate_deg_s, bool rates_known) const {
    return turn_quiet(heading_rate_deg_s, dip_rate_deg_s, rates_known, 0.0);
  }
  // The same with the heading rate judged against the larger of its threshold and
  // `heading_rate_noise_deg_s`, the rate's own noise (accel_monitor measures it: at 10 Hz a MEMS
  // compass's rate over 0.8 s scatters by more than 1.5 deg/s at rest).
  bool turn_quiet(double heading_rate_deg_s, double dip_rate_deg_s, bool rates_known, double heading_rate_noise_deg_s) const {
    return rates_known && heading_rate_quiet(heading_rate_deg_s, heading_rate_noise_deg_s) &&
           std::isfinite(dip_rate_deg_s) && std::abs(dip_rate_deg_s) <= dip_rate_threshold_deg_s_;
  }
  bool heading_rate_quiet(double heading_rate_deg_s, double heading_rate_noise_deg_s) const {
    return std::isfinite(heading_rate_deg_s) && std::abs(heading_rate_deg_s) <= heading_rate_limit(heading_rate_noise_deg_s);
  }
  double heading_rate_limit(double heading_rate_noise_deg_s) const {
    return std::max(turn_rate_threshold_deg_s_, heading_rate_noise_deg_s);
  }
  double turn_rate_threshold_deg_s() const { return turn_rate_threshold_deg_s_; }
  // Both gates quiet, with the dip rate and "rates known" (acc_g: the low-passed specific force).
  bool quiet(const Eigen::Vector3d& acc_g, double heading_rate_deg_s, double dip_rate_deg_s, bool rates_known,
             bool acc_is_specific_force) const {
    return (!acc_is_specific_force || accel_quiet(acc_g)) && turn_quiet(heading_rate_deg_s, dip_rate_deg_s, rates_known);
  }
  // "At rest" for the procedures that must not run in flight (calibration over CAN, the compass
  // swing): attitude valid, no accel/turn gate, hold-off, missing sample or sensor fault on the
  // published solution, and both gates quiet by this rule on its (per-sample) values.
  bool at_rest(const AttitudeSolution& s, bool acc_is_specific_force) const {
    constexpr FlagWord kMoving = flag::kAccelGate | flag::kTurnGate | flag::kHoldOff | flag::kNoSample |
                                 flag::kMagFaults | flag::kAccFaults;
    if (!s.attitude_valid || (s.flags & kMoving) != 0) return false;
    return quiet(s.acc_g, s.heading_rate_deg_s, acc_is_specific_force);
  }
  // Both gates quiet. acc_is_specific_force false (a 2-axis tilt sensor gives angles, no |f|):
  // only the turn gate can judge.
  bool quiet(const Eigen::Vector3d& acc_g, double heading_rate_deg_s, bool acc_is_specific_force) const {
    return (!acc_is_specific_force || accel_quiet(acc_g)) && turn_quiet(heading_rate_deg_s);
  }

 private:
  double accel_threshold_g_;
  double turn_rate_threshold_deg_s_;
  double dip_rate_threshold_deg_s_;
};

}  // namespace strapdown
