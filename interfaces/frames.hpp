// The frame and sign conventions every part shares (see README "Conventions").
// Body FRD, navigation NED, Euler 3-2-1: heading psi, pitch theta (nose up +), roll phi (right
// wing down +). C_bn = R1(phi) * R2(theta) * R3(psi) takes a NED vector into the body frame.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <numbers>

#include "interfaces/units.hpp"

namespace strapdown {

inline double deg_to_rad(double deg) { return deg * kRadPerDeg; }
inline double rad_to_deg(double rad) { return rad * kDegPerRad; }

// [0, 360)
inline double wrap_360(double deg) {
  // Within one turn fmod is exact and returns deg itself: skip it (the same bits, a third of the
  // cost). -360 itself takes the general path (fmod gives -0 there, which is kept).
  if (deg >= 0.0 && deg < 360.0) return deg;
  if (deg > -360.0 && deg < 0.0) {
    double w = deg + 360.0;
    if (w >= 360.0) w -= 360.0;
    return w;
  }
  double w = std::fmod(deg, 360.0);
  if (w < 0.0) w += 360.0;
  if (w >= 360.0) w -= 360.0;  // fmod of -tiny + 360 rounds to 360
  return w;
}
// [-180, 180)
inline double wrap_180(double deg) { return wrap_360(deg + 180.0) - 180.0; }

inline Eigen::Matrix3d body_from_ned(double heading_rad, double pitch_rad, double roll_rad) {
  const double cps = std::cos(heading_rad), sps = std::sin(heading_rad);
  const double cth = std::cos(pitch_rad), sth = std::sin(pitch_rad);
  const double cph = std::cos(roll_rad), sph = std::sin(roll_rad);
  Eigen::Matrix3d r3, r2, r1;
  r3 << cps, sps, 0, -sps, cps, 0, 0, 0, 1;
  r2 << cth, 0, -sth, 0, 1, 0, sth, 0, cth;
  r1 << 1, 0, 0, 0, cph, sph, 0, -sph, cph;
  return r1 * r2 * r3;
}

// Earth field in NED from strength, inclination (down +) and declination (east +).
inline Eigen::Vector3d field_ned(double total_G, double dip_deg, double declination_deg) {
  const double h = total_G * std::cos(deg_to_rad(dip_deg));
  return {h * std::cos(deg_to_rad(declination_deg)), h * std::sin(deg_to_rad(declination_deg)),
          total_G * std::sin(deg_to_rad(dip_deg))};
}

}  // namespace strapdown
