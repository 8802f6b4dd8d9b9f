// Simulator options shared by `simulate` and `run --sensors sim:PROFILE`.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "libraries/node_config/node_config.hpp"
#include "platform/linux/cli/number_checks.hpp"
#include "platform/sim/trajectory.hpp"

namespace strapdown::cli {

struct SimOptions {
  sim::ProfileOptions profile;
  std::string sensor_errors = "table1";  // table1 | none
  std::optional<double> dip_deg;
  std::optional<double> field_G;
  std::optional<std::uint32_t> seed;
  std::vector<double> hard_iron_mG;  // 3 values, body FRD (overrides sim.hard_iron_G)
  std::vector<double> soft_iron;     // 9 values, row-major (overrides sim.soft_iron)
  bool gyro = false;                 // fit the simulated rate gyro (gyro.present = true)
  std::vector<double> gyro_bias_dps;  // 3 values (overrides sim.gyro_bias_dps)
  std::string turbulence = "none";
  std::optional<double> vibration_g;
  std::optional<double> vibration_dps;
  std::optional<double> vibration_rpm;

  void add_to(CLI::App& app) {
    app.add_option("--heading-deg", profile.heading_deg, "initial heading (static: the heading)")
        ->check(finite_in(-360.0, 360.0));
    app.add_option("--pitch-deg", profile.pitch_deg, "static pitch")->check(finite_in(-90.0, 90.0));
    app.add_option("--roll-deg", profile.roll_deg, "static roll")->check(finite_in(-180.0, 180.0));
    app.add_option("--swing-rate-deg-s", profile.swing_rate_deg_s, "swing: rate of the ground swing")
        ->check(finite_in(-360.0, 360.0));
    app.add_option("--tilt-limit-deg", profile.tilt_limit_deg, "tilt-sweep: pitch and roll amplitude")
        ->check(finite_in(0.0, 90.0, Ends::kOpenAbove));
    app.add_option("--speed-kt", profile.speed_kt, "turn/cruise: true airspeed")->check(positive_up_to(1000.0));
    app.add_option("--turn-rate-deg-s", profile.turn_rate_deg_s, "turn: rate (3 = standard rate; negative: left)")
        ->check(finite_in(-60.0, 60.0));
    app.add_option("--roll-rate-deg-s", profile.roll_rate_deg_s, "turn: roll-in/roll-out rate")
        ->check(positive_up_to(360.0));
    app.add_option("--straight-s", profile.straight_s, "turn: straight and level before the turn")
        ->check(finite_in(0.0, 1e7));
    app.add_option("--turn-s", profile.turn_s, "turn: time at the established bank")->check(finite_in(0.0, 1e7));
    app.add_option("--rest-s", profile.rest_s, "tumble: held still and level this long before tumbling; swing: still this long on every 45 deg line")
        ->check(finite_in(0.0, 1e6));
    app.add_option("--gust-g", profile.gust_g, "cruise: turbulence amplitude")->check(finite_in(0.0, 10.0));
    app.add_option("--speed-change-kt", profile.speed_change_kt, "cruise: amplitude of the slow speed changes")
        ->check(finite_in(0.0, 1000.0));
    app.add_option("--slip-fraction", profile.slip_fraction,
                   "turn: uncoordinated, bank = (1 - f) x the coordinated bank (> 0 slip, < 0 skid)")
        ->check(finite_in(-1.0, 1.0));
    app.add_option("--climb-deg", profile.climb_deg, "climb/takeoff: flight path angle of the climb (and descent)")
        ->check(finite_in(0.0, 30.0));
    app.add_option("--climb-s", profile.climb_s, "climb: time climbing and time descending")->check(finite_in(0.0, 1e6));
    app.add_option("--transition-s", profile.transition_s, "climb/takeoff: duration of each pull-up, push-over, rotation")
        ->check(finite_in(0.1, 100.0));
    app.add_option("--takeoff-accel-g", profile.takeoff_accel_g, "takeoff: acceleration of the run, g (rotation at --speed-kt)")
        ->check(finite_in(0.01, 1.0));
    app.add_option("--turbulence", turbulence, "none | light | moderate: attitude upsets and vertical gusts over the profile")
        ->check(CLI::IsMember({"none", "light", "moderate"}));
    app.add_option("--vibration-g", vibration_g, "engine vibration (shaft rpm/60 and 2-blade pass 2*rpm/60): peak in the specific force on body z, half on x and y, g")
        ->check(finite_in(0.0, 10.0));
    app.add_option("--vibration-dps", vibration_dps, "engine vibration: peak in the angular rate on body z, half on x and y, deg/s")
        ->check(finite_in(0.0, 100.0));
    app.add_option("--vibration-rpm", vibration_rpm, "engine vibration: propeller speed, rpm (2 blades; default 2400: 40 and 80 Hz)")
        ->check(finite_in(0.0, 20000.0));
    app.add_flag("--gyro", gyro, "fit the simulated rate gyro (gyro.present): gyro_x/y/z_dps columns, AHRS mode");
    app.add_option("--gyro-bias-dps", gyro_bias_dps, "gyro turn-on bias X,Y,Z, deg/s (overrides sim.gyro_bias_dps)")
        ->delimiter(',')->expected(3)->check(finite_in(-100.0, 100.0));
    app.add_option("--dip-deg", dip_deg, "Earth field inclination (overrides sim.dip_deg)")->check(finite_in(-90.0, 90.0));
    app.add_option("--field-G", field_G, "Earth field strength (overrides sim.field_total_G)")->check(positive_up_to(10.0));
    app.add_option("--seed", seed, "noise seed (overrides sim.seed)");
    app.add_option("--hard-iron-mG", hard_iron_mG, "hard iron X,Y,Z in mG, body FRD (overrides sim.hard_iron_G)")
        ->delimiter(',')->expected(3)->check(finite_in(-1e5, 1e5));
    app.add_option("--soft-iron", soft_iron, "soft-iron matrix, 9 values row-major (overrides sim.soft_iron)")
        ->delimiter(',')->expected(9)->check(finite_in(-100.0, 100.0));
    app.add_option("--sensor-errors", sensor_errors,
                   "table1: the note's Table 1 sensor errors, noise and a 12-bit ADC; mems: MEMS-grade "
                   "sensors (7 mG field noise per axis, 3 mg accelerometer noise, a 0.015 deg/s/rtHz gyro "
                   "with up to 0.5 deg/s bias); none: ideal sensors and a 24-bit ADC")
        ->check(CLI::IsMember({"table1", "mems", "none"}));
  }

  // The trajectory options with the named choices resolved.
  sim::ProfileOptions profile_options() const {
    sim::ProfileOptions p = profile;
    p.turbulence = sim::turbulence_from_name(turbulence).value_or(sim::Turbulence::kNone);
    return p;
  }

  // Applies the overrides to a configuration.
  void apply(NodeConfig& config) const {
    if (dip_deg) config.sim.dip_deg = *dip_deg;
    if (field_G) config.sim.field_total_G = *field_G;
    if (seed) config.sim.seed = *seed;
    if (hard_iron_mG.size() == 3) config.sim.hard_iron_G = {1e-3 * hard_iron_mG[0], 1e-3 * hard_iron_mG[1], 1e-3 * hard_iron_mG[2]};
    if (soft_iron.size() == 9) config.sim.soft_iron = soft_iron;
    if (gyro) config.gyro.present = true;
    if (vibration_g) config.sim.vibration_g = *vibration_g;
    if (vibration_dps) config.sim.vibration_dps = *vibration_dps;
    if (vibration_rpm) config.sim.vibration_rpm = *vibration_rpm;
    SimConfig& s = config.sim;
    if (sensor_errors == "none") {
      s.mag_noise_G = s.mag_linearity_fs = s.mag_hysteresis_fs = s.mag_repeatability_fs = 0.0;
      s.sensitivity_mismatch_per_C = 0.0;
      s.acc_noise_g = s.acc_offset_g = 0.0;
      s.gyro_bias_dps = {0.0, 0.0, 0.0};
      s.gyro_bias_tempco_dps_per_C = s.gyro_scale_error = s.gyro_misalignment_deg = s.gyro_noise_dps_rt_Hz = 0.0;
      config.mag.adc_bits = 24;
      config.acc.adc_bits = 24;
      config.gyro.adc_bits = 24;
    } else if (sensor_errors == "mems") {
      // A MEMS IMU and magnetometer (issue 10: 5-8 mG field noise per axis).
      s.mag_noise_G = 0.007;
      s.acc_noise_g = 0.003;
      s.gyro_noise_dps_rt_Hz = 0.015;
      s.gyro_bias_dps = {0.5, -0.4, 0.3};
      s.gyro_bias_tempco_dps_per_C = 0.01;
      s.gyro_scale_error = 0.005;
      s.gyro_misalignment_deg = 0.2;
    }
    if (gyro_bias_dps.size() == 3) s.gyro_bias_dps = gyro_bias_dps;
  }
};

}  // namespace strapdown::cli
