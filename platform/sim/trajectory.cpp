#include "platform/sim/trajectory.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>

#include "interfaces/frames.hpp"

namespace strapdown::sim {
namespace {
constexpr double kG = 9.80665;          // m/s^2 per g
constexpr double kMsPerKt = 0.514444;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

Eigen::Vector3d specific_force_g(double heading_deg, double pitch_deg, double roll_deg,
                                 const Eigen::Vector3d& accel_ned_m_s2) {
  const Eigen::Vector3d f_ned = (accel_ned_m_s2 - Eigen::Vector3d(0, 0, kG)) / kG;
  return body_from_ned(deg_to_rad(heading_deg), deg_to_rad(pitch_deg), deg_to_rad(roll_deg)) * f_ned;
}
}  // namespace

Trajectory::Trajectory(const ProfileOptions& options) : options_(options) {
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Turbulence as a few incommensurate sines: smooth, bounded, repeatable from the seed.
  for (int i = 0; i < 5; ++i) {
    gusts_.push_back({options.gust_g / std::sqrt(5.0) * (0.5 + unit(rng)), 0.1 + 1.4 * unit(rng),
                      kTwoPi * unit(rng)});
  }
  if (options.turbulence != Turbulence::kNone) {
    const bool moderate = options.turbulence == Turbulence::kModerate;
    // rms of each channel: vertical g, roll, pitch, yaw deg
    const std::array<double, 4> rms = moderate ? std::array<double, 4>{0.15, 3.0, 1.5, 1.0}
                                               : std::array<double, 4>{0.05, 1.0, 0.5, 0.3};
    std::mt19937 turbulence_rng(options.seed ^ 0x5bd1e995u);
    for (std::size_t c = 0; c < 4; ++c) {
      // Five sines of equal amplitude give rms = A * sqrt(5 / 2).
      const double amplitude = rms[c] / std::sqrt(2.5);
      for (int i = 0; i < 5; ++i) {
        turbulence_[c].push_back({amplitude, 0.1 + 1.4 * unit(turbulence_rng), kTwoPi * unit(turbulence_rng)});
      }
    }
  }
}

Eigen::Vector3d Trajectory::body_rate_dps(double t) const {
  constexpr double h = 1e-4;  // s
  auto c_bn = [this](double tau) {
    const VehicleState s = at(tau);
    return body_from_ned(deg_to_rad(s.heading_deg), deg_to_rad(s.pitch_deg), deg_to_rad(s.roll_deg));
  };
  // C_bn(t + h) = exp(-[w x] 2h) C_bn(t - h): the rotation vector of the step is -2h w.
  const Eigen::Matrix3d step = c_bn(t + h) * c_bn(t - h).transpose();
  const Eigen::AngleAxisd aa(step);
  return -rad_to_deg(aa.angle() / (2.0 * h)) * aa.axis();
}

void Trajectory::add_turbulence(double t, VehicleState& s) const {
  auto channel = [&](std::size_t c, double& rate) {
    double v = 0.0;
    rate = 0.0;
    for (const Gust& g : turbulence_[c]) {
      const double w = kTwoPi * g.frequency_Hz;
      v += g.amplitude * std::sin(w * t + g.phase);
      rate += g.amplitude * w * std::cos(w * t + g.phase);
    }
    return v;
  };
  double unused = 0.0, yaw_rate = 0.0;
  const double vertical_g = channel(0, unused);
  const double d_roll = channel(1, unused);
  const double d_pitch = channel(2, unused);
  const double d_yaw = channel(3, yaw_rate);
  // The motion the base profile flies, recovered from its specific force: a_n = g (C_nb f + down).
  const Eigen::Matrix3d c_bn = body_from_ned(deg_to_rad(s.heading_deg), deg_to_rad(s.pitch_deg), deg_to_rad(s.roll_deg));
  Eigen::Vector3d accel_m_s2 = kG * (c_bn.transpose() * s.specific_force_body_g + Eigen::Vector3d(0, 0, 1));
  const double psi = deg_to_rad(s.heading_deg);
  accel_m_s2 += Eigen::Vector3d(0, 0, -kG * vertical_g);  // up positive
  // The banked lift (which carries the gust load too) accelerates the aircraft sideways.
  accel_m_s2 += kG * (1.0 + vertical_g) * std::tan(deg_to_rad(d_roll)) * Eigen::Vector3d(-std::sin(psi), std::cos(psi), 0.0);
  s.heading_deg = wrap_360(s.heading_deg + d_yaw);
  s.pitch_deg += d_pitch;
  s.roll_deg = wrap_180(s.roll_deg + d_roll);
  s.turn_rate_deg_s += yaw_rate;
  s.specific_force_body_g = specific_force_g(s.heading_deg, s.pitch_deg, s.roll_deg, accel_m_s2);
}

std::optional<TurnTimeline> Trajectory::turn_timeline() const {
  if (options_.kind != ProfileKind::kTurn) return std::nullopt;
  const double v = options_.speed_kt * kMsPerKt;
  // The bank's size: turn_at applies the direction (a left turn, a negative rate, banks left).
  const double bank_deg = rad_to_deg(std::atan(v * deg_to_rad(std::abs(options_.turn_rate_deg_s)) / kG));
  const double roll_s = bank_deg / options_.roll_rate_deg_s;
  const double t0 = options_.straight_s;
  return TurnTimeline{t0, t0 + roll_s, t0 + roll_s + options_.turn_s, t0 + 2 * roll_s + options_.turn_s, bank_deg};
}

VehicleState Trajectory::at(double t) const {
  VehicleState s = base_at(t);
  if (options_.turbulence != Turbulence::kNone) add_turbulence(t, s);
  return s;
}

VehicleState Trajectory::base_at(double t) const {
  const ProfileOptions& o = options_;
  VehicleState s;
  switch (o.kind) {
    case ProfileKind::kStatic:
      s.heading_deg = wrap_360(o.heading_deg);
      s.pitch_deg = o.pitch_deg;
      s.roll_deg = o.roll_deg;
      break;
    case ProfileKind::kSwing:
      if (o.rest_s > 0.0 && o.swing_rate_deg_s != 0.0) {
        // A compass rose: still for rest_s on every 45 deg line from heading_deg, turned on to the
        // next at the swing rate (the installer's swing, stop and go).
        const double turn_s = 45.0 / std::abs(o.swing_rate_deg_s);
        const double cycle_s = o.rest_s + turn_s;
        const double line = std::floor(t / cycle_s);
        const double moving_s = std::max(0.0, t - line * cycle_s - o.rest_s);
        const double sign = o.swing_rate_deg_s > 0.0 ? 1.0 : -1.0;
        s.heading_deg = wrap_360(o.heading_deg + sign * 45.0 * line + o.swing_rate_deg_s * moving_s);
        s.turn_rate_deg_s = moving_s > 0.0 ? o.swing_rate_deg_s : 0.0;
        break;
      }
      s.heading_deg = wrap_360(o.heading_deg + o.swing_rate_deg_s * t);
      s.turn_rate_deg_s = o.swing_rate_deg_s;
      break;
    case ProfileKind::kTiltSweep:
      s.heading_deg = wrap_360(o.heading_deg + 360.0 * t / o.sweep_heading_period_s);
      s.pitch_deg = o.tilt_limit_deg * std::sin(kTwoPi * t / o.sweep_pitch_period_s);
      s.roll_deg = o.tilt_limit_deg * std::sin(kTwoPi * t / o.sweep_roll_period_s + 1.0);
      s.turn_rate_deg_s = 360.0 / o.sweep_heading_period_s;
      break;
    case ProfileKind::kTurn:
      return turn_at(t);
    case ProfileKind::kCruise:
      return cruise_at(t);
    case ProfileKind::kTumble:
      return tumble_at(t);
    case ProfileKind::kOrientations24:
      return orientations24_at(t);
    case ProfileKind::kClimb:
      return climb_at(t);
    case ProfileKind::kTakeoff:
      return takeoff_at(t);
  }
  // Rotations about the sensor itself: no linear acceleration.
  s.specific_force_body_g = specific_force_g(s.heading_deg, s.pitch_deg, s.roll_deg, Eigen::Vector3d::Zero());
  return s;
}

// Bank follows the roll rate in and out; in a coordinated turn tan(bank) = V * omega / g, so the
// heading rate is g tan(bank) / V at every instant and the heading is its integral.
VehicleState Trajectory::turn_at(double t) const {
  const ProfileOptions& o = options_;
  const TurnTimeline tl = *turn_timeline();
  const double v = o.speed_kt * kMsPerKt;
  const double a = deg_to_rad(o.roll_rate_deg_s);  // rad/s
  const double bank = deg_to_rad(tl.bank_deg);
  const double sign = o.turn_rate_deg_s >= 0 ? 1.0 : -1.0;
  // integral of tan(a*tau) d tau from 0 to x = -ln(cos(a x)) / a
  auto ramp_integral = [a](double x) { return -std::log(std::cos(a * x)) / a; };
  const double roll_s = tl.bank_established_s - tl.roll_in_start_s;
  double bank_rad = 0.0;
  double integral = 0.0;  // integral of tan(bank) dt so far
  if (t <= tl.roll_in_start_s) {
    bank_rad = 0.0;
  } else if (t <= tl.bank_established_s) {
    const double x = t - tl.roll_in_start_s;
    bank_rad = a * x;
    integral = ramp_integral(x);
  } else if (t <= tl.roll_out_start_s) {
    bank_rad = bank;
    integral = ramp_integral(roll_s) + std::tan(bank) * (t - tl.bank_established_s);
  } else if (t <= tl.roll_out_end_s) {
    const double remaining = tl.roll_out_end_s - t;
    bank_rad = a * remaining;
    integral = 2 * ramp_integral(roll_s) + std::tan(bank) * o.turn_s - ramp_integral(remaining);
  } else {
    integral = 2 * ramp_integral(roll_s) + std::tan(bank) * o.turn_s;
  }
  VehicleState s;
  const double omega = sign * kG * std::tan(bank_rad) / v;  // rad/s
  s.heading_deg = wrap_360(o.heading_deg + sign * rad_to_deg(kG * integral / v));
  // The turn rate is flown; an uncoordinated turn banks less (slip) or more (skid) for it.
  s.roll_deg = sign * rad_to_deg(bank_rad) * (1.0 - o.slip_fraction);
  s.pitch_deg = 0.0;
  s.turn_rate_deg_s = rad_to_deg(omega);
  const double psi = deg_to_rad(s.heading_deg);
  const Eigen::Vector3d centripetal(-v * omega * std::sin(psi), v * omega * std::cos(psi), 0.0);
  s.specific_force_body_g = specific_force_g(s.heading_deg, s.pitch_deg, s.roll_deg, centripetal);
  return s;
}

VehicleState Trajectory::cruise_at(double t) const {
  const ProfileOptions& o = options_;
  VehicleState s;
  s.heading_deg = wrap_360(o.heading_deg);
  double vertical_g = 0.0;
  for (const Gust& g : gusts_) vertical_g += g.amplitude * std::sin(kTwoPi * g.frequency_Hz * t + g.phase);
  // Gusts also rock the aircraft a little.
  const bool gusty = o.gust_g > 0.0;
  s.pitch_deg = o.pitch_deg + (gusty ? vertical_g / o.gust_g : 0.0);   // about +/-1 deg
  s.roll_deg = gusty ? 3.0 * std::sin(kTwoPi * 0.21 * t) : 0.0;
  const double w = kTwoPi / o.speed_change_period_s;
  const double along_m_s2 = o.speed_change_kt * kMsPerKt * w * std::cos(w * t);  // d/dt of dV sin(wt)
  const double psi = deg_to_rad(s.heading_deg);
  const Eigen::Vector3d accel(along_m_s2 * std::cos(psi), along_m_s2 * std::sin(psi), -vertical_g * kG);
  s.specific_force_body_g = specific_force_g(s.heading_deg, s.pitch_deg, s.roll_deg, accel);
  return s;
}

// Hand-held tumble: slow rotations through every orientation (heading, pitch to +/-80 and roll
// all the way round), about the sensor itself.
VehicleState Trajectory::tumble_at(double t) const {
  VehicleState s;
  if (t < options_.rest_s) {
    s.heading_deg = wrap_360(options_.heading_deg);
    s.specific_force_body_g = specific_force_g(s.heading_deg, 0.0, 0.0, Eigen::Vector3d::Zero());
    return s;
  }
  t -= options_.rest_s;  // the tumble starts where it would have at t = 0
  s.heading_deg = wrap_360(options_.heading_deg + 360.0 * t / 41.0);
  s.pitch_deg = 80.0 * std::sin(kTwoPi * t / 29.0);
  s.roll_deg = wrap_180(360.0 * t / 17.0);
  s.specific_force_body_g = specific_force_g(s.heading_deg, s.pitch_deg, s.roll_deg, Eigen::Vector3d::Zero());
  return s;
}

// The note's "24 orientations": level, inverted, each wing down, nose up, nose down -- each at
// headings 0, 90, 180, 270 -- held, with a linear move in Euler angles (shortest way) between.
VehicleState Trajectory::orientations24_at(double t) const {
  static constexpr std::array<std::array<double, 2>, 6> kFaces{{{0, 0}, {0, 180}, {0, 90}, {0, -90}, {90, 0}, {-90, 0}}};
  auto attitude = [this](std::size_t i) {
    const std::array<double, 2>& face = kFaces[(i / 4) % 6];  // pitch, roll
    return std::array<double, 3>{wrap_360(options_.heading_deg + 90.0 * static_cast<double>(i % 4)), face[0], face[1]};
  };
  const double step_s = options_.hold_s + options_.move_s;
  const double k = std::max(0.0, t) / step_s;
  const auto i = std::min<std::size_t>(23, static_cast<std::size_t>(k));
  const double into_s = std::max(0.0, t) - static_cast<double>(i) * step_s;
  std::array<double, 3> a = attitude(i);
  double rate_deg_s = 0.0;
  if (i < 23 && into_s > options_.hold_s) {
    const std::array<double, 3> b = attitude(i + 1);
    const double u = std::min(1.0, (into_s - options_.hold_s) / options_.move_s);
    const double dh = wrap_180(b[0] - a[0]);
    rate_deg_s = dh / options_.move_s;
    a = {wrap_360(a[0] + u * dh), a[1] + u * (b[1] - a[1]), wrap_180(a[2] + u * wrap_180(b[2] - a[2]))};
  }
  VehicleState s;
  s.heading_deg = a[0];
  s.pitch_deg = a[1];
  s.roll_deg = a[2];
  s.turn_rate_deg_s = rate_deg_s;
  s.specific_force_body_g = specific_force_g(s.heading_deg, s.pitch_deg, s.roll_deg, Eigen::Vector3d::Zero());
  return s;
}

namespace {
// A smooth change from 0 to 1 over [0, 1] (half a cosine) and its derivative.
double smooth_step(double u) { return u <= 0 ? 0.0 : u >= 1 ? 1.0 : 0.5 * (1.0 - std::cos(std::numbers::pi * u)); }
double smooth_step_rate(double u) { return u <= 0 || u >= 1 ? 0.0 : 0.5 * std::numbers::pi * std::sin(std::numbers::pi * u); }

// Wings level along heading psi, flight path angle gamma changing at gamma_rate (rad, rad/s), speed
// v changing at v_rate: the acceleration of the velocity V (cos g cos psi, cos g sin psi, -sin g).
Eigen::Vector3d path_acceleration(double psi, double gamma, double gamma_rate, double v, double v_rate) {
  const Eigen::Vector3d along(std::cos(gamma) * std::cos(psi), std::cos(gamma) * std::sin(psi), -std::sin(gamma));
  const Eigen::Vector3d normal(-std::sin(gamma) * std::cos(psi), -std::sin(gamma) * std::sin(psi), -std::cos(gamma));
  return v_rate * along + v * gamma_rate * normal;
}
}  // namespace

// Climb and descent: the pitch follows the flight path (a constant angle of attack is folded
// into it); each pull-up and push-over is a normal acceleration V * dgamma/dt.
VehicleState Trajectory::climb_at(double t) const {
  const ProfileOptions& o = options_;
  const double v = o.speed_kt * kMsPerKt;
  const double g1 = deg_to_rad(o.climb_deg);
  const double T = o.transition_s;
  // Phases: level, up, climb, level-off, level, down, descend, level-off, level.
  const std::array<double, 4> starts{o.straight_s, o.straight_s + T + o.climb_s, o.straight_s + 2 * T + o.climb_s + o.straight_s,
                                     o.straight_s + 3 * T + 2 * o.climb_s + o.straight_s};
  const std::array<double, 4> deltas{g1, -g1, -g1, g1};
  double gamma = 0.0, gamma_rate = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    const double u = (t - starts[i]) / T;
    gamma += deltas[i] * smooth_step(u);
    gamma_rate += deltas[i] * smooth_step_rate(u) / T;
  }
  VehicleState s;
  s.heading_deg = wrap_360(o.heading_deg);
  s.pitch_deg = rad_to_deg(gamma);
  const double psi = deg_to_rad(s.heading_deg);
  s.specific_force_body_g = specific_force_g(s.heading_deg, s.pitch_deg, 0.0, path_acceleration(psi, gamma, gamma_rate, v, 0.0));
  return s;
}

// Take-off: run-up at rest, the run (a constant acceleration along the runway: the accelerometer
// reads it as nose-up tilt, atan(0.25) = 14 deg), rotation and lift-off, a steady climb.
VehicleState Trajectory::takeoff_at(double t) const {
  const ProfileOptions& o = options_;
  const double accel = o.takeoff_accel_g * kG;
  const double v_rotate = o.speed_kt * kMsPerKt;
  const double run_s = v_rotate / accel;
  const double rotate_start = o.straight_s + run_s;
  const double T = o.transition_s;
  const double psi = deg_to_rad(o.heading_deg);
  VehicleState s;
  s.heading_deg = wrap_360(o.heading_deg);
  Eigen::Vector3d a_n = Eigen::Vector3d::Zero();
  if (t > o.straight_s && t <= rotate_start) {
    a_n = path_acceleration(psi, 0.0, 0.0, accel * (t - o.straight_s), accel);
  } else if (t > rotate_start) {
    const double u = (t - rotate_start) / T;
    const double gamma = deg_to_rad(o.climb_deg) * smooth_step(u);
    const double gamma_rate = deg_to_rad(o.climb_deg) * smooth_step_rate(u) / T;
    s.pitch_deg = rad_to_deg(gamma) + 2.0 * smooth_step(u);  // 2 deg of angle of attack once flying
    a_n = path_acceleration(psi, gamma, gamma_rate, v_rotate, 0.0);
  }
  s.specific_force_body_g = specific_force_g(s.heading_deg, s.pitch_deg, 0.0, a_n);
  return s;
}

std::optional<Turbulence> turbulence_from_name(const std::string& name) {
  if (name == "none") return Turbulence::kNone;
  if (name == "light") return Turbulence::kLight;
  if (name == "moderate") return Turbulence::kModerate;
  return std::nullopt;
}

std::optional<ProfileKind> profile_from_name(const std::string& name) {
  if (name == "static") return ProfileKind::kStatic;
  if (name == "swing") return ProfileKind::kSwing;
  if (name == "tilt-sweep") return ProfileKind::kTiltSweep;
  if (name == "turn") return ProfileKind::kTurn;
  if (name == "cruise") return ProfileKind::kCruise;
  if (name == "tumble") return ProfileKind::kTumble;
  if (name == "orientations24") return ProfileKind::kOrientations24;
  if (name == "climb") return ProfileKind::kClimb;
  if (name == "takeoff") return ProfileKind::kTakeoff;
  return std::nullopt;
}

const char* profile_name(ProfileKind kind) {
  switch (kind) {
    case ProfileKind::kStatic: return "static";
    case ProfileKind::kSwing: return "swing";
    case ProfileKind::kTiltSweep: return "tilt-sweep";
    case ProfileKind::kTurn: return "turn";
    case ProfileKind::kCruise: return "cruise";
    case ProfileKind::kTumble: return "tumble";
    case ProfileKind::kOrientations24: return "orientations24";
    case ProfileKind::kClimb: return "climb";
    case ProfileKind::kTakeoff: return "takeoff";
  }
  return "?";
}

}  // namespace strapdown::sim
