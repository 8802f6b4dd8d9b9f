#include "libraries/heading_math/heading_math.hpp"

#include <cmath>

#include "interfaces/frames.hpp"

namespace strapdown::heading_math {

Tilt tilt_from_specific_force(const Eigen::Vector3d& f) {
  return {std::atan2(f.x(), std::hypot(f.y(), f.z())), std::atan2(-f.y(), -f.z())};
}

Eigen::Vector2d horizontal_field(const Eigen::Vector3d& m, const Tilt& t) {
  const double cth = std::cos(t.pitch_rad), sth = std::sin(t.pitch_rad);
  const double cph = std::cos(t.roll_rad), sph = std::sin(t.roll_rad);
  return {m.x() * cth + (m.y() * sph + m.z() * cph) * sth, m.y() * cph - m.z() * sph};
}

double heading_deg(const Eigen::Vector2d& h) { return wrap_360(rad_to_deg(std::atan2(-h.y(), h.x()))); }

double uncompensated_heading_deg(const Eigen::Vector3d& m) {
  return wrap_360(rad_to_deg(std::atan2(-m.y(), m.x())));
}

}  // namespace strapdown::heading_math
