// Vehicle trajectories for the simulator: attitude and specific force as functions of time.
// Specific force is computed from the motion (f = C_bn (a_n - g_n)), so a coordinated turn
// reads as the real thing does: no lateral force, |f| = 1/cos(bank).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace strapdown::sim {

enum class ProfileKind { kStatic, kSwing, kTiltSweep, kTurn, kCruise, kTumble, kOrientations24 };

struct ProfileOptions {
  ProfileKind kind = ProfileKind::kStatic;
  // static
  double heading_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
  // swing (level turn on the ground)
  double swing_rate_deg_s = 6.0;
  // tilt-sweep: all headings while pitch and roll swing up to the limit
  double tilt_limit_deg = 60.0;
  double sweep_heading_period_s = 60.0;
  double sweep_pitch_period_s = 23.0;
  double sweep_roll_period_s = 37.0;
  // turn: straight and level, roll in, coordinated turn, roll out, straight and level
  double speed_kt = 100.0;
  double turn_rate_deg_s = 3.0;
  double roll_rate_deg_s = 5.0;
  double straight_s = 20.0;
  double turn_s = 60.0;
  // cruise: gusts and speed changes
  double gust_g = 0.15;
  double speed_change_kt = 10.0;
  double speed_change_period_s = 40.0;
  // orientations24: the note's 24-point routine -- each of 6 faces down, at 4 headings, held
  // still for hold_s, then a smooth move of move_s to the next.
  double hold_s = 3.0;
  double move_s = 2.0;
  // tumble: held still and level at heading_deg for rest_s first (a calibration started on the
  // ground at rest, then the unit tumbled)
  double rest_s = 0.0;
  std::uint32_t seed = 1;
};

struct VehicleState {
  double heading_deg = 0;  // true heading of the body, [0, 360)
  double pitch_deg = 0;
  double roll_deg = 0;
  Eigen::Vector3d specific_force_body_g{0, 0, -1};
  double turn_rate_deg_s = 0;  // true rate of heading change
};

struct TurnTimeline {
  double roll_in_start_s, bank_established_s, roll_out_start_s, roll_out_end_s, bank_deg;
};

class Trajectory {
 public:
  explicit Trajectory(const ProfileOptions& options);
  VehicleState at(double t_s) const;
  const ProfileOptions& options() const { return options_; }
  // The turn profile's phases (other profiles: nullopt).
  std::optional<TurnTimeline> turn_timeline() const;

 private:
  VehicleState turn_at(double t_s) const;
  VehicleState cruise_at(double t_s) const;
  VehicleState tumble_at(double t_s) const;
  VehicleState orientations24_at(double t_s) const;
  ProfileOptions options_;
  struct Gust {
    double amplitude, frequency_Hz, phase;
  };
  std::vector<Gust> gusts_;  // built once, at construction
};

std::optional<ProfileKind> profile_from_name(const std::string& name);
const char* profile_name(ProfileKind kind);

}  // namespace strapdown::sim
