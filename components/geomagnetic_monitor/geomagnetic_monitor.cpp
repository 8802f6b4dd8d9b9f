#include "components/geomagnetic_monitor/geomagnetic_monitor.hpp"

#include <cmath>

#include "interfaces/frames.hpp"
#include "interfaces/units.hpp"

namespace strapdown {
namespace {
constexpr double kEarthMeanRadius_m = 6371008.8;
}  // namespace

double distance_m(const PositionFix& a, const PositionFix& b) {
  // Haversine: well conditioned for the short moves that matter here.
  const double lat1 = deg_to_rad(a.lat_deg), lat2 = deg_to_rad(b.lat_deg);
  const double dlat = lat2 - lat1, dlon = deg_to_rad(b.lon_deg - a.lon_deg);
  const double h = std::sin(dlat / 2) * std::sin(dlat / 2) +
                   std::cos(lat1) * std::cos(lat2) * std::sin(dlon / 2) * std::sin(dlon / 2);
  const double ground_m = 2.0 * kEarthMeanRadius_m * std::asin(std::min(1.0, std::sqrt(h)));
  return std::hypot(ground_m, b.alt_m - a.alt_m);
}

GeomagneticMonitor::GeomagneticMonitor(const GeomagneticConfig& config, const MonitorConfig& monitor,
                                       const AttitudeConfig& attitude, const GeomagneticModel* model,
                                       PositionPort* position, SolutionQueue& in, SolutionQueue& out)
    : model_(model),
      position_(position),
      in_(in),
      out_(out),
      recompute_distance_m_(config.recompute_distance_m),
      recompute_period_ns_(from_seconds(config.recompute_period_s)),
      strength_tolerance_(config.field_strength_tolerance_pct / 100.0),
      dip_tolerance_deg_(config.dip_tolerance_deg),
      blackout_H_nT_(config.blackout_H_nT),
      caution_H_nT_(config.caution_H_nT),
      gates_(monitor),
      acc_is_specific_force_(attitude.tilt_sensor == TiltSensorKind::kAccelerometer) {}

void GeomagneticMonitor::run(const FrameContext& /*frame*/) {
  // Amended in place in the input queue and copied once, into the next.
  AttitudeSolution* solution = in_.front_latest();
  if (solution == nullptr) return;  // attitude_heading always publishes
  assess(*solution);
  out_.push(*solution);
  in_.pop_front();
}

bool GeomagneticMonitor::needs_evaluation(const PositionFix& fix, TimeNs time_ns) const {
  if (!have_reference_) return true;
  if (fix.decimal_year != reference_fix_.decimal_year) return true;
  // A clock that went backward (a replay restarted) is treated like a period elapsed.
  if (time_ns < reference_time_ns_ || time_ns - reference_time_ns_ >= recompute_period_ns_) return true;
  return distance_m(reference_fix_, fix) > recompute_distance_m_;
}

void GeomagneticMonitor::assess(AttitudeSolution& s) {
  PositionFix fix;
  if (model_ == nullptr || position_ == nullptr || !position_->latest(fix) || !fix.valid) {
    // No position now: no declination, so no true heading, and no reference to check the
    // measured field against.
    have_reference_ = false;
    s.flags |= flag::kNoPosition;
    return;
  }
  if (needs_evaluation(fix, s.time_ns)) {
    // Allocation-free (GeographicLib's spherical-harmonic sum works on the stack), ~10 us for
    // a degree-12 model; done at most once a period or a move, so the loop stays in budget.
    reference_ = model_->evaluate(fix.decimal_year, fix.lat_deg, fix.lon_deg, fix.alt_m);
    reference_fix_ = fix;
    reference_time_ns_ = s.time_ns;
    have_reference_ = true;
    ++counters_.evaluation_count;
  }
  s.model_field_G = reference_.F_nT / kNtPerGauss;
  s.declination_deg = reference_.declination_deg;
  s.heading_true_deg = wrap_360(s.heading_mag_deg + reference_.declination_deg);
  if (!reference_.within_time_window) s.flags |= flag::kModelExpired;
  if (reference_.H_nT < blackout_H_nT_) {
    s.flags |= flag::kBlackout;
  } else if (reference_.H_nT < caution_H_nT_) {
    s.flags |= flag::kCaution;
  }
  check_field(s);
}

void GeomagneticMonitor::check_field(AttitudeSolution& s) const {
  // A faulty or missing magnetometer sample is already flagged; comparing it would only add a
  // second, misleading reason.
  if (s.flags & (flag::kMagFaults | flag::kNoSample)) return;
  // An uncalibrated head measures hard iron, soft iron and gain errors along with the Earth's
  // field (a real sensor read 425-448 mG against a 498 mG model): comparing that with the model
  // would be a false alarm, not a disturbance. The check needs the calibrated field; until there
  // is one, the `uncalibrated` flag is the reason nothing is judged.
  if (s.flags & flag::kUncalibrated) return;
  const double model_F_G = reference_.F_nT / kNtPerGauss;
  if (!std::isfinite(s.field_strength_G) || model_F_G <= 0.0) return;
  bool disturbed = std::abs(s.field_strength_G - model_F_G) > strength_tolerance_ * model_F_G;
  // The measured dip leans on the tilt sensor's gravity: during accelerations and turns it is
  // the tilt reference that is wrong (accel_monitor flags that), not the field.
  // Judged on the low-passed vectors (vibration and noise averaged) and from the rates
  // themselves, not from accel_monitor's flags: the least-squares rates are quiet on real
  // sensor noise, so the check is not switched off by noise; it is off only while the body
  // really turns or rotates, or the rates are not known yet.
  const bool tilt_trusted = (s.flags & (flag::kAccFaults | flag::kPitchLimit)) == 0 &&
                            gates_.quiet(s.acc_filtered_g, s.heading_rate_deg_s, s.dip_rate_deg_s, s.rates_known,
                                         acc_is_specific_force_);
  if (tilt_trusted && std::isfinite(s.dip_deg) &&
      std::abs(s.dip_deg - reference_.inclination_deg) > dip_tolerance_deg_) {
    disturbed = true;
  }
  if (disturbed) s.flags |= flag::kMagDisturbance;
}

}  // namespace strapdown
