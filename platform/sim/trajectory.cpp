#include "platform/sim/trajectory.hpp"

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
}

std::optional<TurnTimeline> Trajectory::turn_timeline() const {
  if (options_.kind != ProfileKind::kTurn) return std::nullopt;
  const double v = options_.speed_kt * kMsPerKt;
  const double bank_deg = rad_to_deg(std::atan(v * deg_to_rad(options_.turn_rate_deg_s) / kG));
  const double roll_s = bank_deg / options_.roll_rate_deg_s;
  const double t0 = options_.straight_s;
  return TurnTimeline{t0, t0 + roll_s, t0 + roll_s + options_.turn_s, t0 + 2 * roll_s + options_.turn_s, bank_deg};
}

VehicleState Trajectory::at(double t) const {
  const ProfileOptions& o = options_;
  VehicleState s;
  switch (o.kind) {
    case ProfileKind::kStatic:
      s.heading_deg = wrap_360(o.heading_deg);
      s.pitch_deg = o.pitch_deg;
      s.roll_deg = o.roll_deg;
      break;
    case ProfileKind::kSwing:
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
  s.roll_deg = sign * rad_to_deg(bank_rad);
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

std::optional<ProfileKind> profile_from_name(const std::string& name) {
  if (name == "static") return ProfileKind::kStatic;
  if (name == "swing") return ProfileKind::kSwing;
  if (name == "tilt-sweep") return ProfileKind::kTiltSweep;
  if (name == "turn") return ProfileKind::kTurn;
  if (name == "cruise") return ProfileKind::kCruise;
  if (name == "tumble") return ProfileKind::kTumble;
  if (name == "orientations24") return ProfileKind::kOrientations24;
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
  }
  return "?";
}

}  // namespace strapdown::sim
