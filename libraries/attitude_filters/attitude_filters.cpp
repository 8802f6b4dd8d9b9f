#include "libraries/attitude_filters/attitude_filters.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace strapdown::ahrs {
namespace {
Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}
}  // namespace

double wrap_pi(double rad) {
  double w = std::fmod(rad + std::numbers::pi, 2.0 * std::numbers::pi);
  if (w < 0) w += 2.0 * std::numbers::pi;
  return w - std::numbers::pi;
}

Euler euler_from(const Eigen::Quaterniond& q_nb) {
  const Eigen::Matrix3d c_nb = q_nb.toRotationMatrix();
  return {std::atan2(c_nb(1, 0), c_nb(0, 0)), -std::asin(std::clamp(c_nb(2, 0), -1.0, 1.0)),
          std::atan2(c_nb(2, 1), c_nb(2, 2))};
}

Eigen::Quaterniond quaternion_from(double heading_rad, double pitch_rad, double roll_rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(heading_rad, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()));
}

void rotate_body(Eigen::Quaterniond& q_nb, const Eigen::Vector3d& rotation_rad) {
  const double angle = rotation_rad.norm();
  Eigen::Quaterniond dq;
  if (angle < 1e-12) {
    dq = Eigen::Quaterniond(1.0, 0.5 * rotation_rad.x(), 0.5 * rotation_rad.y(), 0.5 * rotation_rad.z());
  } else {
    const double s = std::sin(0.5 * angle) / angle;
    dq = Eigen::Quaterniond(std::cos(0.5 * angle), s * rotation_rad.x(), s * rotation_rad.y(), s * rotation_rad.z());
  }
  q_nb = q_nb * dq;
  q_nb.normalize();
}

void set_heading(Eigen::Quaterniond& q_nb, double heading_rad) {
  const Euler e = euler_from(q_nb);
  q_nb = quaternion_from(heading_rad, e.pitch_rad, e.roll_rad);
}

void MahonyFilter::update(const FilterInput& in) {
  const Eigen::Vector3d predicted_down = down_in_body(q_);
  Eigen::Vector3d down = in.down_body;
  if (in.lateral_weight < 1.0) {
    const Eigen::Vector3d& e = in.lateral_axis_body;
    down -= (1.0 - in.lateral_weight) * (in.down_body - predicted_down).dot(e) * e;
  }
  const Eigen::Vector3d e_gravity = in.gravity_weight * in.gravity_noise_share * down.cross(predicted_down);
  Eigen::Vector3d e_heading = Eigen::Vector3d::Zero();
  if (in.have_heading) e_heading = wrap_pi(in.heading_rad - euler_from(q_).heading_rad) * predicted_down;
  bias_ -= (gains_.ki * e_gravity + gains_.ki_heading * e_heading) * in.dt_s;
  const Eigen::Vector3d rate = in.gyro_rad_s - bias_ + gains_.kp * e_gravity + gains_.kp_heading * e_heading;
  rotate_body(q_, rate * in.dt_s);
}

void MekfFilter::reset(const Eigen::Quaterniond& q_nb, const Eigen::Vector3d& bias_rad_s, double tilt_sigma_rad,
                       double heading_sigma_rad, double bias_sigma_rad_s) {
  q_ = q_nb;
  bias_ = bias_rad_s;
  p_.setZero();
  const Eigen::Vector3d down = down_in_body(q_);
  // Body-frame attitude covariance: tilt_sigma across nav down, heading_sigma about it.
  p_.topLeftCorner<3, 3>() = tilt_sigma_rad * tilt_sigma_rad * Eigen::Matrix3d::Identity() +
                             (heading_sigma_rad * heading_sigma_rad - tilt_sigma_rad * tilt_sigma_rad) * down * down.transpose();
  p_.bottomRightCorner<3, 3>() = bias_sigma_rad_s * bias_sigma_rad_s * Eigen::Matrix3d::Identity();
}

void MekfFilter::set_heading(double heading_rad, double sigma_rad) {
  ahrs::set_heading(q_, heading_rad);
  // Forget what the old heading was correlated with; keep the tilt and bias knowledge.
  const Eigen::Vector3d down = down_in_body(q_);
  const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - down * down.transpose();
  const Eigen::Matrix3d paa = across * p_.topLeftCorner<3, 3>() * across;
  p_.topLeftCorner<3, 3>() = paa + sigma_rad * sigma_rad * down * down.transpose();
  p_.topRightCorner<3, 3>() = across * p_.topRightCorner<3, 3>();
  p_.bottomLeftCorner<3, 3>() = p_.topRightCorner<3, 3>().transpose();
}

void MekfFilter::propagate(const Eigen::Vector3d& rate, double dt) {
  rotate_body(q_, rate * dt);
  // Phi = [[A, -I dt], [0, I]], A = exp(-[w x] dt), in blocks (3x3 products only).
  const Eigen::Matrix3d a = Eigen::AngleAxisd(-rate.norm() * dt, rate.norm() > 1e-12 ? Eigen::Vector3d(rate.normalized())
                                                                                      : Eigen::Vector3d::UnitX())
                                .toRotationMatrix();
  const Eigen::Matrix3d paa = p_.topLeftCorner<3, 3>();
  const Eigen::Matrix3d pab = p_.topRightCorner<3, 3>();
  const Eigen::Matrix3d pbb = p_.bottomRightCorner<3, 3>();
  const Eigen::Matrix3d new_pab = a * pab - dt * pbb;
  Eigen::Matrix3d new_paa = (a * paa - dt * pab.transpose()) * a.transpose() - dt * new_pab;
  const double qg = noise_.gyro_rad_s_rt_Hz * noise_.gyro_rad_s_rt_Hz * dt;
  const double qb = noise_.bias_rad_s_rt_s * noise_.bias_rad_s_rt_s * dt;
  new_paa.diagonal().array() += qg;
  p_.topLeftCorner<3, 3>() = 0.5 * (new_paa + new_paa.transpose());
  p_.topRightCorner<3, 3>() = new_pab;
  p_.bottomLeftCorner<3, 3>() = new_pab.transpose();
  p_.bottomRightCorner<3, 3>().diagonal().array() += qb;
}

void MekfFilter::inject(const Eigen::Matrix<double, 6, 1>& dx) {
  rotate_body(q_, dx.head<3>());
  bias_ += dx.tail<3>();
}

void MekfFilter::update(const FilterInput& in) {
  propagate(in.gyro_rad_s - bias_, in.dt_s);
  if (in.gravity_weight > 1e-3) {
    const Eigen::Vector3d predicted = down_in_body(q_);
    Eigen::Matrix<double, 3, 6> h = Eigen::Matrix<double, 3, 6>::Zero();
    h.leftCols<3>() = skew(predicted);
    h.rightCols<3>() = -skew(in.velocity_over_g_s) * in.corrected_rate_projection / in.corrected_force_g;
    const double r = noise_.gravity_rad_rt_s * noise_.gravity_rad_rt_s / (in.gravity_weight * in.gravity_noise_share * in.dt_s);
    const Eigen::Matrix<double, 6, 3> pht = p_ * h.transpose();
    Eigen::Matrix3d s = h * pht;
    s.diagonal().array() += r;
    // Along the lateral axis the noise is r / lateral_weight (capped: 1e6 r is no information).
    if (in.lateral_weight < 1.0) {
      const Eigen::Vector3d& e = in.lateral_axis_body;
      s += r * (1.0 / std::max(in.lateral_weight, 1e-6) - 1.0) * e * e.transpose();
    }
    const Eigen::Matrix<double, 6, 3> k = pht * s.inverse();
    inject(k * (in.down_body - predicted));
    p_ -= k * pht.transpose();
    p_ = 0.5 * (p_ + p_.transpose()).eval();
  }
  if (in.have_heading) {
    // y = psi_meas - psi = e . d - tan(I) e . n (e the body-frame attitude error, d down and n the
    // field's horizontal direction, both in the body): the heading compensated with a tilt wrong
    // about n is wrong by tan(I) times that. The tilt part is counted as noise (its variance from
    // the filter's own tilt covariance) and not observed: the compass is no tilt reference the
    // node would trust (measured with it observed: uncorrected iron pulled the bank 10 deg).
    const Eigen::Vector3d predicted = down_in_body(q_);
    double tilt_coupling_rad2 = 0.0;
    const Eigen::Vector3d field_nav = q_ * in.heading_field_body;
    const double horizontal = std::hypot(field_nav.x(), field_nav.y());
    if (horizontal > 1e-9 * std::max(1.0, std::abs(field_nav.z()))) {
      const Eigen::Vector3d north_nav(field_nav.x() / horizontal, field_nav.y() / horizontal, 0.0);
      const Eigen::Vector3d c = (field_nav.z() / horizontal) * (q_.conjugate() * north_nav);
      tilt_coupling_rad2 = c.dot(p_.topLeftCorner<3, 3>() * c);
    }
    const Eigen::Matrix<double, 6, 1> pht = p_.leftCols<3>() * predicted;
    const double s = predicted.dot(pht.head<3>()) + tilt_coupling_rad2 +
                     noise_.heading_rad_rt_s * noise_.heading_rad_rt_s / in.dt_s;
    const Eigen::Matrix<double, 6, 1> k = pht / s;
    inject(k * wrap_pi(in.heading_rad - euler_from(q_).heading_rad));
    p_ -= k * pht.transpose();
    p_ = 0.5 * (p_ + p_.transpose()).eval();
  }
}

bool MekfFilter::update_bias_from_field_drift(const Eigen::Vector3d& unit_field, const Eigen::Vector3d& drift_rad_s,
                                              double sigma_rad_s, double chi2_gate) {
  // Along the field the drift says nothing (a rotation about u leaves u where it is).
  const Eigen::Vector3d r = drift_rad_s - unit_field * unit_field.dot(drift_rad_s);
  Eigen::Matrix<double, 3, 6> h = Eigen::Matrix<double, 3, 6>::Zero();
  h.rightCols<3>() = -skew(unit_field);
  const Eigen::Matrix<double, 6, 3> pht = p_ * h.transpose();
  Eigen::Matrix3d s = h * pht;
  s.diagonal().array() += sigma_rad_s * sigma_rad_s;
  const Eigen::Matrix3d s_inv = s.inverse();
  if (!(r.dot(s_inv * r) <= chi2_gate)) return false;
  const Eigen::Matrix<double, 6, 3> k = pht * s_inv;
  inject(k * r);
  p_ -= k * pht.transpose();
  p_ = 0.5 * (p_ + p_.transpose()).eval();
  return true;
}

void MekfFilter::inflate_bias(double sigma_rad_s) {
  p_.bottomRightCorner<3, 3>().diagonal().array() += sigma_rad_s * sigma_rad_s;
}

double MekfFilter::tilt_sigma_rad() const {
  const Eigen::Vector3d down = down_in_body(q_);
  const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - down * down.transpose();
  return std::sqrt(0.5 * (across * p_.topLeftCorner<3, 3>() * across).trace());
}

double MekfFilter::bias_sigma_rad_s() const {
  const Eigen::Vector3d down = down_in_body(q_);
  const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - down * down.transpose();
  return std::sqrt(0.5 * (across * p_.bottomRightCorner<3, 3>() * across).trace());
}

}  // namespace strapdown::ahrs
