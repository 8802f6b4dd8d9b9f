// ahrs_data: the measurements behind components/ahrs/README.md -- the two candidate filters (MEKF,
// Mahony) and compass-only mode on the same simulated flights through the node's real topology
// (platform/sim/sim_flight.hpp), and the time series of the AHRS figure. Errors are counted on the
// samples each mode publishes as valid (for the gyro modes: its own AHRS solution, flag ahrs).
//   ahrs_data compare OUT.csv   one row per flight and mode: errors and validity
//   ahrs_data series OUT.csv    a turn and a disturbance, AHRS against compass-only, per sample
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "interfaces/frames.hpp"
#include "platform/linux/geomagnetic_files.hpp"
#include "platform/sim/sim_flight.hpp"

using namespace strapdown;

namespace {

struct Flight {
  const char* name;
  sim::ProfileOptions profile;
  double duration_s;
  double measure_from_s;          // errors counted from here (after the first alignment)
  void (*tweak)(NodeConfig&);
};

struct Mode {
  const char* name;
  bool gyro;
  AhrsFilterKind filter;
};

struct Metrics {
  double roll_max = 0, pitch_max = 0, heading_max = 0, roll_rms = 0, heading_rms = 0;
  double attitude_valid = 0, heading_valid = 0, attitude_end = 0, heading_end = 0;
  long n = 0, n_att = 0, n_hdg = 0;
};

sim::ProfileOptions turn(double kt) {
  sim::ProfileOptions p;
  p.kind = sim::ProfileKind::kTurn;
  p.speed_kt = kt;
  p.turn_rate_deg_s = 3.0;
  p.straight_s = 40.0;
  const double bank = std::atan(kt * 0.514444 * deg_to_rad(3.0) / 9.80665);
  p.turn_s = 360.0 / 3.0 - rad_to_deg(bank) / p.roll_rate_deg_s;  // 360 deg in all
  return p;
}

std::vector<Flight> flights() {
  std::vector<Flight> f;
  for (double kt : {60.0, 100.0, 160.0}) {
    static char names[3][32];
    char* name = names[kt == 60.0 ? 0 : kt == 100.0 ? 1 : 2];
    std::snprintf(name, 32, "turn360_%03.0fkt", kt);
    f.push_back({name, turn(kt), 200.0, 20.0, [](NodeConfig&) {}});
  }
  sim::ProfileOptions cruise;
  cruise.kind = sim::ProfileKind::kCruise;
  cruise.gust_g = 0.0;
  cruise.speed_change_kt = 0.0;
  cruise.turbulence = sim::Turbulence::kLight;
  f.push_back({"vibration_0.3g_light_turb", cruise, 120.0, 20.0, [](NodeConfig& c) {
                 c.sim.vibration_g = 0.3;
                 c.sim.vibration_dps = 1.0;
               }});
  sim::ProfileOptions moderate = cruise;
  moderate.turbulence = sim::Turbulence::kModerate;
  f.push_back({"moderate_turb_mems", moderate, 120.0, 20.0, [](NodeConfig& c) {
                 c.sim.mag_noise_G = 0.007;
                 c.sim.acc_noise_g = 0.003;
                 c.sim.gyro_noise_dps_rt_Hz = 0.015;
               }});
  sim::ProfileOptions level = cruise;
  level.turbulence = sim::Turbulence::kNone;
  f.push_back({"bias_1dps_startup", level, 60.0, 55.0, [](NodeConfig& c) { c.sim.gyro_bias_dps = {1.0, 1.0, 1.0}; }});
  sim::ProfileOptions slip = turn(100.0);
  slip.slip_fraction = 0.3;
  f.push_back({"slipping_turn_100kt", slip, 200.0, 20.0, [](NodeConfig&) {}});
  sim::ProfileOptions takeoff;
  takeoff.kind = sim::ProfileKind::kTakeoff;
  takeoff.speed_kt = 60.0;
  takeoff.straight_s = 30.0;
  f.push_back({"takeoff", takeoff, 90.0, 20.0, [](NodeConfig& c) { c.sim.vibration_g = 0.1; }});
  sim::ProfileOptions climb;
  climb.kind = sim::ProfileKind::kClimb;
  climb.straight_s = 30.0;
  f.push_back({"climb_descent", climb, 180.0, 20.0, [](NodeConfig&) {}});
  return f;
}

Metrics measure(const Flight& flight, const Mode& mode) {
  NodeConfig config;
  config.gyro.present = mode.gyro;
  config.ahrs.filter = mode.filter;
  flight.tweak(config);
  Metrics m;
  double roll_sq = 0, heading_sq = 0;
  sim::fly(config, flight.profile, flight.duration_s, [&](const sim::FlightSample& f) {
    const double t = to_seconds(f.solution.time_ns);
    if (t < flight.measure_from_s) return;
    ++m.n;
    const AttitudeSolution& s = f.solution;
    // A gyro mode is judged on its own solution: the compass-only fallback while aligning does
    // not count for it (it counts as not valid).
    const bool own = !mode.gyro || (s.flags & flag::kAhrs);
    if (s.attitude_valid && own) {
      ++m.n_att;
      const double dr = std::abs(wrap_180(s.roll_deg - f.truth.roll_deg));
      const double dp = std::abs(s.pitch_deg - f.truth.pitch_deg);
      m.roll_max = std::max(m.roll_max, dr);
      m.pitch_max = std::max(m.pitch_max, dp);
      roll_sq += dr * dr;
      m.attitude_end = std::max(dr, dp);
    }
    if (s.heading_valid && own) {
      ++m.n_hdg;
      const double dh = std::abs(wrap_180(s.heading_mag_deg - f.truth_heading_mag_deg));
      m.heading_max = std::max(m.heading_max, dh);
      heading_sq += dh * dh;
      m.heading_end = dh;
    }
  });
  m.attitude_valid = 100.0 * static_cast<double>(m.n_att) / static_cast<double>(m.n);
  m.heading_valid = 100.0 * static_cast<double>(m.n_hdg) / static_cast<double>(m.n);
  m.roll_rms = m.n_att ? std::sqrt(roll_sq / static_cast<double>(m.n_att)) : 0.0;
  m.heading_rms = m.n_hdg ? std::sqrt(heading_sq / static_cast<double>(m.n_hdg)) : 0.0;
  return m;
}

int compare(std::FILE* out) {
  const Mode modes[] = {{"compass", false, AhrsFilterKind::kMekf},
                        {"mekf", true, AhrsFilterKind::kMekf},
                        {"mahony", true, AhrsFilterKind::kMahony}};
  std::fprintf(out, "flight,mode,attitude_valid_pct,heading_valid_pct,roll_max_deg,pitch_max_deg,roll_rms_deg,"
                    "heading_max_deg,heading_rms_deg,attitude_err_end_deg,heading_err_end_deg\n");
  std::printf("%-28s %-8s %7s %7s %8s %8s %8s %8s %8s %8s %8s\n", "flight", "mode", "att%", "hdg%", "roll.max",
              "pitch.mx", "roll.rms", "hdg.max", "hdg.rms", "att.end", "hdg.end");
  for (const Flight& f : flights()) {
    for (const Mode& mode : modes) {
      const Metrics m = measure(f, mode);
      std::fprintf(out, "%s,%s,%.2f,%.2f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f\n", f.name, mode.name, m.attitude_valid,
                   m.heading_valid, m.roll_max, m.pitch_max, m.roll_rms, m.heading_max, m.heading_rms, m.attitude_end,
                   m.heading_end);
      std::printf("%-28s %-8s %7.2f %7.2f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f\n", f.name, mode.name,
                  m.attitude_valid, m.heading_valid, m.roll_max, m.pitch_max, m.roll_rms, m.heading_max, m.heading_rms,
                  m.attitude_end, m.heading_end);
    }
  }
  return 0;
}

// A 100 kt standard-rate 360 deg turn, then a magnetic disturbance (a 150 mG field for 30 s,
// which the geomagnetic monitor flags against WMM2025 -- the head is calibrated: the simulated
// sensor has no iron, so its calibration is the identity, stored as a calibration; without one
// the disturbance check is off): compass-only and AHRS (the chosen filter)
// on the same sensor data. The flight: near Wellington, NZ (dip -66 deg), on 1 July 2026.
int series(std::FILE* out) {
  sim::ProfileOptions p = turn(100.0);
  p.straight_s = 30.0;
  NodeConfig base;
  base.position.source = PositionSource::kConfig;
  base.position.lat_deg = -41.3;
  base.position.lon_deg = 174.8;
  base.position.decimal_year = 2026.5;
  GeomagneticModel::LoadResult loaded = load_geomagnetic_model(base.geomagnetic);
  if (!loaded.model) {
    std::fprintf(stderr, "ahrs_data: %s\n", loaded.error.c_str());
    return 2;
  }
  const GeomagneticField field = loaded.model->evaluate(2026.5, -41.3, 174.8, 0.0);
  base.sim.field_total_G = field.F_nT / 100000.0;
  base.sim.dip_deg = field.inclination_deg;
  base.sim.declination_deg = field.declination_deg;
  const double disturbance_from = 200.0, disturbance_to = 230.0;
  // The simulated head has no iron: its calibration is the identity, but a stored one.
  struct Calibrated final : CalibrationSource {
    Calibrated() { table.calibrated = true; }
    const Calibration& active() const override { return table; }
    Calibration table;
  } calibrated;
  std::fprintf(out, "mode,time_s,truth_roll_deg,roll_deg,attitude_valid,truth_heading_deg,heading_deg,heading_valid,"
                    "heading_mode\n");
  for (bool gyro : {false, true}) {
    long k = 0;
    NodeConfig config = base;
    config.gyro.present = gyro;
    sim::fly(
        config, p, 260.0,
        [&](const sim::FlightSample& f) {
          if (k++ % 10 != 0) return;  // 10 Hz is plenty for a figure
          const AttitudeSolution& s = f.solution;
          std::fprintf(out, "%s,%.2f,%.4f,%.4f,%d,%.4f,%.4f,%d,%s\n", gyro ? "ahrs" : "compass", to_seconds(s.time_ns),
                       f.truth.roll_deg, s.roll_deg, s.attitude_valid ? 1 : 0, f.truth_heading_mag_deg,
                       s.heading_mag_deg, s.heading_valid ? 1 : 0, heading_mode_name(s.heading_mode));
        },
        [&](sim::SimSensorPort& sensor, double t) {
          const bool on = t >= disturbance_from && t < disturbance_to;
          sensor.faults().extra_field_G = on ? Eigen::Vector3d(0.15, 0.0, 0.0) : Eigen::Vector3d::Zero();
        },
        loaded.model.get(), &calibrated);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: ahrs_data compare|series OUT.csv\n");
    return 2;
  }
  std::FILE* out = std::fopen(argv[2], "w");
  if (out == nullptr) {
    std::fprintf(stderr, "ahrs_data: cannot write %s\n", argv[2]);
    return 2;
  }
  const std::string what = argv[1];
  int rc = 2;
  if (what == "compare") rc = compare(out);
  else if (what.rfind("debug", 0) == 0) {
    for (const Flight& f : flights()) {
      if (what != std::string("debug:") + f.name) continue;
      NodeConfig config;
      config.gyro.present = true;
      f.tweak(config);
      long k = 0;
      sim::fly(config, f.profile, f.duration_s, [&](const sim::FlightSample& x) {
        if (k++ % 200 != 0) return;
        const AttitudeSolution& s = x.solution;
        std::printf("%6.1f att %d hdg %d %-8s flags %08x roll %7.2f/%7.2f hdg %7.2f/%7.2f bias %.3f %.3f %.3f\n",
                    to_seconds(s.time_ns), s.attitude_valid, s.heading_valid, heading_mode_name(s.heading_mode), s.flags,
                    s.roll_deg, x.truth.roll_deg, s.heading_mag_deg, x.truth_heading_mag_deg, s.gyro_bias_dps.x(),
                    s.gyro_bias_dps.y(), s.gyro_bias_dps.z());
      });
    }
    rc = 0;
  }
  else if (what == "series") rc = series(out);
  else std::fprintf(stderr, "ahrs_data: unknown data set '%s'\n", argv[1]);
  std::fclose(out);
  return rc;
}
