#include "libraries/heading_math/heading_math.hpp"

#include <cmath>

#include "interfaces/frames.hpp"

namespace strapdown::heading_math {

namespace {
// sqrt(f_y^2 + f_z^2). hypot's care against overflow and underflow costs more than the rest of the
// tilt's arithmetic; within 1e+-100 the squares can do neither, so there the square root of their
// sum (correctly rounded, within 1 ulp of hypot), and hypot outside (and for NaN, where the
// comparisons are false: hypot(NaN, inf) is inf).
double across_of(const Eigen::Vector3d& f) {
  const double sum_sq = f.y() * f.y() + f.z() * f.z();
  return sum_sq >= 1e-200 && sum_sq <= 1e200 ? std::sqrt(sum_sq) : std::hypot(f.y(), f.z());
}
}  // namespace

Tilt tilt_from_specific_force(const Eigen::Vector3d& f) {
  return {std::atan2(f.x(), across_of(f)), std::atan2(-f.y(), -f.z())};
}

ForceTilt tilt_and_trig_from_specific_force(const Eigen::Vector3d& f) {
  const double across = across_of(f);
  ForceTilt t{{std::atan2(f.x(), across), std::atan2(-f.y(), -f.z())}, {}};
  // Within 1e+-100 the squares neither underflow nor overflow, so the ratios keep full precision;
  // the comparisons are false for NaN, and `across` > 0 keeps the roll's ratios defined.
  const double length = std::sqrt(f.x() * f.x() + across * across);
  if (across >= 1e-100 && length <= 1e100) {
    t.trig = {f.x() / length, across / length, -f.y() / across, -f.z() / across};
  } else {
    t.trig = trig_of(t.angles);
  }
  return t;
}

TiltTrig trig_of(const Tilt& t) {
  return {std::sin(t.pitch_rad), std::cos(t.pitch_rad), std::sin(t.roll_rad), std::cos(t.roll_rad)};
}

Eigen::Vector2d horizontal_field(const Eigen::Vector3d& m, const TiltTrig& t) {
  const double cth = t.cos_pitch, sth = t.sin_pitch;
  const double cph = t.cos_roll, sph = t.sin_roll;
  return {m.x() * cth + (m.y() * sph + m.z() * cph) * sth, m.y() * cph - m.z() * sph};
}

Eigen::Vector2d horizontal_field(const Eigen::Vector3d& m, const Tilt& t) { return horizontal_field(m, trig_of(t)); }

double heading_deg(const Eigen::Vector2d& h) { return wrap_360(rad_to_deg(std::atan2(-h.y(), h.x()))); }

double uncompensated_heading_deg(const Eigen::Vector3d& m) {
  return wrap_360(rad_to_deg(std::atan2(-m.y(), m.x())));
}

}  // namespace strapdown::heading_math
