// geomagnetic_monitor: the geomagnetic model in the pipeline, between attitude_heading and
// accel_monitor. With a position it gives the declination and the true heading, flags the
// blackout and caution zones from the model's horizontal intensity, and checks the measured
// field against the model (strength and dip) for magnetic disturbances. accel_monitor then
// applies the hold time to kMagDisturbance and kBlackout like to every heading-invalidating flag.
// Design note: README.md beside this file.
#pragma once

#include "libraries/geomagnetic_model/geomagnetic_model.hpp"
#include "libraries/motion_gates/motion_gates.hpp"
#include "libraries/node_config/node_config.hpp"
#include "interfaces/position_port.hpp"
#include "interfaces/queues.hpp"
#include "interfaces/runnable.hpp"

namespace strapdown {

class GeomagneticMonitor final : public Runnable {
 public:
  // model or position may be null: then there is no reference field (kNoPosition stays set).
  // Its config: [geomagnetic]; [monitor]'s gate thresholds and [attitude]'s tilt sensor kind
  // decide when the measured dip can be judged.
  GeomagneticMonitor(const GeomagneticConfig& config, const MonitorConfig& monitor, const AttitudeConfig& attitude,
                     const GeomagneticModel* model, PositionPort* position, SolutionQueue& in, SolutionQueue& out);
  void run(const FrameContext& frame) override;

  // Applies the model to one solution (used by run and by tests).
  void assess(AttitudeSolution& solution);

  bool has_reference() const { return have_reference_; }
  const GeomagneticField& reference() const { return reference_; }
  const PositionFix& reference_position() const { return reference_fix_; }
  struct Counters {
    long evaluation_count = 0;  // model evaluations (first fix, moves, periods, new dates)
  };
  const Counters& counters() const { return counters_; }

 private:
  bool needs_evaluation(const PositionFix& fix, TimeNs time_ns) const;
  void check_field(AttitudeSolution& s) const;

  const GeomagneticModel* model_;
  PositionPort* position_;
  SolutionQueue& in_;
  SolutionQueue& out_;
  double recompute_distance_m_;
  TimeNs recompute_period_ns_;
  double strength_tolerance_;     // fraction of F
  double dip_tolerance_deg_;
  double blackout_H_nT_;
  double caution_H_nT_;
  MotionGates gates_;             // the tilt reference is trusted for the dip only when
                                  // accel_monitor's gates would stay quiet
  bool acc_is_specific_force_;    // false with a 2-axis tilt sensor (angles, no |a| to judge)

  bool have_reference_ = false;
  GeomagneticField reference_{};
  PositionFix reference_fix_{};
  TimeNs reference_time_ns_ = 0;
  Counters counters_{};
};

// Great-circle distance on a sphere of the Earth's mean radius, combined with the height change.
// Accurate to ~0.5 %: plenty for deciding when to re-evaluate the model.
double distance_m(const PositionFix& a, const PositionFix& b);

}  // namespace strapdown
