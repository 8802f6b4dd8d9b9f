// Vehicle trajectories for the simulator: attitude and specific force as functions of time.
// Specific force is computed from the motion (f = C_bn (a_n - g_n)), so a coordinated turn
// reads as the real thing does: no lateral force, |f| = 1/cos(bank).
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace strapdown::sim {

enum class ProfileKind { kStatic, kSwing, kTiltSweep, kTurn, kCruise, kTumble, kOrientations24, kClimb, kTakeoff };

// Atmospheric turbulence laid over any profile: attitude upsets and vertical gusts (the aircraft
// rolls with its lift, so a gust-induced bank accelerates it sideways like a coordinated turn and
// the accelerometer keeps reading "level" -- the hard case for an AHRS).
//   light:    vertical 0.05 g rms, roll 1.0 deg, pitch 0.5 deg, yaw 0.3 deg rms
//   moderate: vertical 0.15 g rms, roll 3.0 deg, pitch 1.5 deg, yaw 1.0 deg rms
enum class Turbulence { kNone, kLight, kModerate };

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
  // turn: uncoordinated. The bank is (1 - slip_fraction) of the coordinated bank for the same
  // turn rate: > 0 slips (too little bank, the ball to the inside), < 0 skids.
  double slip_fraction = 0.0;
  // climb: level straight_s, climb at climb_deg for climb_s, level straight_s, descend at
  // -climb_deg for climb_s, level; each change of flight path a smooth pull of transition_s.
  // takeoff: still for straight_s (run-up), the take-off run at takeoff_accel_g to speed_kt,
  // rotation to climb_deg + 2 deg of pitch over transition_s, then a steady climb.
  double climb_deg = 5.0;
  double climb_s = 30.0;
  double transition_s = 4.0;
  double takeoff_accel_g = 0.25;
  Turbulence turbulence = Turbulence::kNone;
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
  // swing: with rest_s > 0 the swing stops for rest_s on every 45 deg line (a compass rose).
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
  // Body angular rate (p, q, r), deg/s, right-handed about body FRD: from C_bn(t) itself (the
  // rotation between t - h and t + h), so it is the rate of exactly the attitude flown.
  Eigen::Vector3d body_rate_dps(double t_s) const;
  const ProfileOptions& options() const { return options_; }
  // The turn profile's phases (other profiles: nullopt).
  std::optional<TurnTimeline> turn_timeline() const;

 private:
  VehicleState turn_at(double t_s) const;
  VehicleState cruise_at(double t_s) const;
  VehicleState tumble_at(double t_s) const;
  VehicleState orientations24_at(double t_s) const;
  VehicleState climb_at(double t_s) const;
  VehicleState takeoff_at(double t_s) const;
  VehicleState base_at(double t_s) const;
  void add_turbulence(double t_s, VehicleState& s) const;
  ProfileOptions options_;
  struct Gust {
    double amplitude, frequency_Hz, phase;
  };
  std::vector<Gust> gusts_;  // built once, at construction
  // Turbulence channels: vertical (g), roll, pitch, yaw (deg); five sines each.
  std::array<std::vector<Gust>, 4> turbulence_;
};

std::optional<ProfileKind> profile_from_name(const std::string& name);
const char* profile_name(ProfileKind kind);
std::optional<Turbulence> turbulence_from_name(const std::string& name);

}  // namespace strapdown::sim
