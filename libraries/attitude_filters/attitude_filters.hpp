// attitude_filters: the two attitude filters the AHRS was chosen between (components/ahrs/README.md has the
// equations and the measurements). Both hold the attitude as a quaternion q_nb (Hamilton, body ->
// NED) and a gyro bias, in fixed-size Eigen types: no heap, O(1) per sample.
//
// Conventions: body FRD, NED; the gravity observation is the measured "down" direction in the
// body, d = -f / |f| (f the specific force); the prediction is C_bn e_down. The heading
// observation is a tilt-compensated magnetic heading (rad).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace strapdown::ahrs {

struct FilterInput {
  Eigen::Vector3d gyro_rad_s{0, 0, 0};  // measured body rate, bias not removed
  double dt_s = 0.0;
  // Gravity observation, used in proportion to its weight (0: none, 1: full trust).
  Eigen::Vector3d down_body{0, 0, 1};
  double gravity_weight = 0.0;
  // The nominal noise density over the one measured (1: calm; < 1: turbulence's upsets seen in
  // the innovations): scales the observation as the weight does.
  double gravity_noise_share = 1.0;
  // With the airspeed known, the observation is corrected for the centripetal acceleration
  // (w - b) x v, so it depends on the bias estimate too: d_meas = d_true - [v' x] db / |f|, with
  // v' = v / g (s) the body velocity over gravity and |f| the corrected specific force (g). Zero:
  // no correction made.
  Eigen::Vector3d velocity_over_g_s{0, 0, 0};
  double corrected_force_g = 1.0;
  // The part of the rate the correction used: P (w - b), P = d d^T for the rate about the
  // vertical only (the turn), I for the whole rate. The bias term is then -[v' x] P db / |f|.
  Eigen::Matrix3d corrected_rate_projection = Eigen::Matrix3d::Identity();
  // The direction (body, unit) along which the gravity observation is no reference -- a turn's
  // centripetal acceleration when the airspeed is unknown -- and the share of the weight left
  // along it (1: as across the rest, 0: nothing observed along it).
  Eigen::Vector3d lateral_axis_body{0, 1, 0};
  double lateral_weight = 1.0;
  // Heading observation (slaving), when the magnetometer is trustworthy.
  bool have_heading = false;
  double heading_rad = 0.0;
  // The field (body, any unit) the heading was computed from with the filter's tilt: a tilt error
  // about the field's horizontal direction moves that heading by tan(dip) times itself, so the
  // MEKF's observation of it is of the heading and that tilt together. Zero: heading alone.
  Eigen::Vector3d heading_field_body{0, 0, 0};
};

// Euler 3-2-1 from q_nb (the DESIGN.md convention).
struct Euler {
  double heading_rad, pitch_rad, roll_rad;
};
Euler euler_from(const Eigen::Quaterniond& q_nb);
Eigen::Quaterniond quaternion_from(double heading_rad, double pitch_rad, double roll_rad);
// Nav "down" seen in the body: C_bn e_down.
inline Eigen::Vector3d down_in_body(const Eigen::Quaterniond& q_nb) {
  return q_nb.conjugate() * Eigen::Vector3d::UnitZ();
}
// q <- q (x) exp(rotation vector / 2): a body-frame rotation applied to q_nb.
void rotate_body(Eigen::Quaterniond& q_nb, const Eigen::Vector3d& rotation_rad);
// Replaces the heading of q_nb, keeping pitch and roll.
void set_heading(Eigen::Quaterniond& q_nb, double heading_rad);
// [-pi, pi)
double wrap_pi(double rad);

// Explicit complementary filter (Mahony, Hamel, Pflimlin 2008, "passive" form):
//   e   = w (d_meas x d_pred) + dpsi d_pred           (dpsi = wrap(psi_mag - psi))
//   w_c = w_meas - b + kp e_g + kp_h e_h
//   b'  = -(ki e_g + ki_h e_h)
//   q'  = 1/2 q (x) (0, w_c)
// Gains in 1/s (continuous): the same behaviour at any sample rate.
class MahonyFilter {
 public:
  struct Gains {
    double kp, ki, kp_heading, ki_heading;
  };
  void reset(const Eigen::Quaterniond& q_nb, const Eigen::Vector3d& bias_rad_s) {
    q_ = q_nb;
    bias_ = bias_rad_s;
  }
  void set_gains(const Gains& gains) { gains_ = gains; }
  void update(const FilterInput& in);
  void set_heading(double heading_rad) { ahrs::set_heading(q_, heading_rad); }
  const Eigen::Quaterniond& attitude() const { return q_; }
  const Eigen::Vector3d& bias() const { return bias_; }

 private:
  Gains gains_{1.0, 0.05, 0.03, 0.0005};
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d bias_{0, 0, 0};
};

// Multiplicative (error-state) extended Kalman filter (Lefferts, Markley, Shuster 1982):
// state x = (dtheta, db), dtheta the body-frame attitude error, q_true = q (x) exp(dtheta / 2).
//   propagate: q <- q (x) exp((w - b) dt / 2);
//              P <- Phi P Phi^T + Q,  Phi = [[exp(-[w x] dt), -I dt], [0, I]],
//              Q = diag(sg^2 dt I, sb^2 dt I)   (gyro noise density, bias random walk)
//   gravity:   z = d_meas, h = C_bn e_down, H = [[h x], -[v' x] P / |f|], R = rg^2 / (w dt) I
//              (v' = v / g with the airspeed known -- the correction goes through b -- else 0;
//              P the part of the rate it used: d d^T, the turn about the vertical)
//   heading:   z = psi_mag, h = psi(q), H = [h_down^T, 0], R = rh^2 / dt
//   update:    K = P H^T (H P H^T + R)^-1, dx = K r, P <- (I - K H) P, inject dx into q and b.
// Measurement noises are densities (rad sqrt(s)): R per sample scales with 1/dt, so the filter
// is the same at 10 Hz and at 1 kHz.
class MekfFilter {
 public:
  struct Noise {
    double gyro_rad_s_rt_Hz;      // rate noise density
    double bias_rad_s_rt_s;       // bias random walk
    double gravity_rad_rt_s;      // gravity-direction observation noise density
    double heading_rad_rt_s;      // magnetic heading observation noise density
  };
  using Matrix6 = Eigen::Matrix<double, 6, 6>;

  void set_noise(const Noise& noise) { noise_ = noise; }
  void reset(const Eigen::Quaterniond& q_nb, const Eigen::Vector3d& bias_rad_s, double tilt_sigma_rad,
             double heading_sigma_rad, double bias_sigma_rad_s);
  void update(const FilterInput& in);
  // Heading snapped to an observation (first alignment), its variance set to sigma^2.
  void set_heading(double heading_rad, double sigma_rad);
  // Bias observed through the field's rotation (components/ahrs/README.md): the field carried back
  // by the bias-corrected gyro drifts, in the body, at drift = db x u when the bias estimate is db
  // short of the truth (u the unit field). z = drift, h = 0, H = [0, -[u x]], R = sigma^2 I: only
  // the two axes across the field are seen. Refused (false, nothing changed) when the normalised
  // innovation r^T S^-1 r exceeds chi2_gate: the field itself moved (a disturbance, a step).
  bool update_bias_from_field_drift(const Eigen::Vector3d& unit_field, const Eigen::Vector3d& drift_rad_s,
                                    double sigma_rad_s, double chi2_gate);
  // The bias variance raised by sigma^2 on every axis: the filter was shown overconfident.
  void inflate_bias(double sigma_rad_s);
  const Eigen::Quaterniond& attitude() const { return q_; }
  const Eigen::Vector3d& bias() const { return bias_; }
  const Matrix6& covariance() const { return p_; }
  // 1-sigma of the tilt (the attitude error across nav down) and of the horizontal bias.
  double tilt_sigma_rad() const;
  double bias_sigma_rad_s() const;

 private:
  void propagate(const Eigen::Vector3d& rate_rad_s, double dt_s);
  void inject(const Eigen::Matrix<double, 6, 1>& dx);

  Noise noise_{2.6e-4, 3.5e-5, 0.005, 0.01};
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d bias_{0, 0, 0};
  Matrix6 p_ = Matrix6::Identity();
};

}  // namespace strapdown::ahrs
