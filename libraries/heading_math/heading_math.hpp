// heading_math: the tilt and heading geometry, once, for every user -- attitude_heading, the
// calibrator's tilt checks, the error-budget tool and the figures -- so that they all use exactly
// this code. Body FRD, Euler 3-2-1 (interfaces/frames.hpp); angles in radians inside, degrees out.
#pragma once

#include <Eigen/Core>

namespace strapdown::heading_math {

struct Tilt {
  double pitch_rad;
  double roll_rad;
};
// The sines and cosines of a tilt, as eq. 2 uses them.
struct TiltTrig {
  double sin_pitch;
  double cos_pitch;
  double sin_roll;
  double cos_roll;
};
// A tilt found from the specific force together with its sines and cosines.
struct ForceTilt {
  Tilt angles;
  TiltTrig trig;
};
// theta = atan2(f_x, sqrt(f_y^2 + f_z^2)), phi = atan2(-f_y, -f_z)
Tilt tilt_from_specific_force(const Eigen::Vector3d& acc_g);
// The same angles (bit for bit), and their sines and cosines as the specific force's own ratios:
// sin theta = f_x / |f|, cos theta = sqrt(f_y^2 + f_z^2) / |f|, sin phi = -f_y / sqrt(f_y^2 + f_z^2),
// cos phi = -f_z / sqrt(f_y^2 + f_z^2). Exact in real arithmetic; in doubles within a few ulp of the
// sincos of the rounded angles (a round trip through atan2 that the ratios skip). It is the
// node's per-sample path: no sincos, and eq. 2 does not wait on the atan2s. Where the ratios are
// not defined or would lose precision (on the vertical, where the roll is arbitrary; |f| zero,
// not finite, or beyond 1e+-100 g) the sincos of the angles, as before.
ForceTilt tilt_and_trig_from_specific_force(const Eigen::Vector3d& acc_g);
// sincos of the angles.
TiltTrig trig_of(const Tilt& tilt);
// eq. 2 in FRD: Xh = mx cos(theta) + (my sin(phi) + mz cos(phi)) sin(theta), Yh = my cos(phi) - mz sin(phi)
Eigen::Vector2d horizontal_field(const Eigen::Vector3d& mag, const TiltTrig& trig);
Eigen::Vector2d horizontal_field(const Eigen::Vector3d& mag, const Tilt& tilt);
// eq. 3 written as atan2: heading = atan2(-Yh, Xh), in [0, 360)
double heading_deg(const Eigen::Vector2d& horizontal);
// The same heading with no tilt compensation (what Figure 4 plots the error of).
double uncompensated_heading_deg(const Eigen::Vector3d& mag);

}  // namespace strapdown::heading_math
