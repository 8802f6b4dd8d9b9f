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
// theta = atan2(f_x, sqrt(f_y^2 + f_z^2)), phi = atan2(-f_y, -f_z)
Tilt tilt_from_specific_force(const Eigen::Vector3d& acc_g);
// eq. 2 in FRD: Xh = mx cos(theta) + (my sin(phi) + mz cos(phi)) sin(theta), Yh = my cos(phi) - mz sin(phi)
Eigen::Vector2d horizontal_field(const Eigen::Vector3d& mag, const Tilt& tilt);
// eq. 3 written as atan2: heading = atan2(-Yh, Xh), in [0, 360)
double heading_deg(const Eigen::Vector2d& horizontal);
// The same heading with no tilt compensation (what Figure 4 plots the error of).
double uncompensated_heading_deg(const Eigen::Vector3d& mag);

}  // namespace strapdown::heading_math
