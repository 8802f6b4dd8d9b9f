// node_config: arbitrary text through parse_config. Either there are errors -- and then no config,
// and each error names a key ("key '...'", "keys '...'", "unknown key '...'") or a line of the
// file ("fuzz.toml:LINE:COLUMN: ...") -- or there is a config and no errors, and every value lies
// in the range the parser documents (libraries/node_config/node_config.cpp, config/strapdown.toml).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "libraries/node_config/node_config.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace strapdown;

namespace {

constexpr const char* kSource = "fuzz.toml";

bool names_key_or_line(const std::string& e) {
  if (e.rfind("key '", 0) == 0 || e.rfind("keys '", 0) == 0 || e.rfind("unknown key '", 0) == 0) return true;
  const std::string prefix = std::string(kSource) + ":";
  if (e.rfind(prefix, 0) != 0) return false;
  const char* p = e.c_str() + prefix.size();
  char* end = nullptr;
  const unsigned long line = std::strtoul(p, &end, 10);
  return end != p && *end == ':' && line >= 1;
}

#define IN_RANGE(value, lo, hi)                                                                   \
  FUZZ_CHECK(std::isfinite(static_cast<double>(value)) && static_cast<double>(value) >= (lo) &&   \
                 static_cast<double>(value) <= (hi),                                              \
             "%s = %g outside [%g, %g]", #value, static_cast<double>(value), static_cast<double>(lo), \
             static_cast<double>(hi))

void check_ranges(const NodeConfig& c) {
  IN_RANGE(c.frame.rate_Hz, 1.0, 1000.0);
  IN_RANGE(c.frame.output_divisor, 1, 1000);
  for (double b : {c.budget.set_reset_sequencer_us, c.budget.sensor_acquisition_us, c.budget.attitude_heading_us,
                   c.budget.accel_monitor_us, c.budget.output_us, c.budget.geomagnetic_monitor_us,
                   c.budget.calibration_store_us, c.budget.status_us, c.budget.can_node_services_us,
                   c.budget.can_calibration_us}) {
    IN_RANGE(b, 1.0, 1e6);
  }
  IN_RANGE(c.mag.adc_bits, 8, 24);
  IN_RANGE(c.mag.adc_ref_V, 1e-3, 10.0);
  IN_RANGE(c.mag.sensitivity_mV_per_V_per_G, 1e-3, 100.0);
  IN_RANGE(c.mag.bridge_supply_V, 0.1, 30.0);
  IN_RANGE(c.mag.amp_gain, 1e-3, 1e5);
  IN_RANGE(c.mag.saturation_margin_counts, 0, 1000);
  IN_RANGE(c.mag.stuck_count, 0, 100000);
  IN_RANGE(c.mag.max_field_G, 0.01, 100.0);
  IN_RANGE(c.mag.sensitivity_tempco_per_C, -0.1, 0.1);
  IN_RANGE(c.mag.reference_temp_C, -100.0, 200.0);
  IN_RANGE(c.acc.adc_bits, 8, 24);
  IN_RANGE(c.acc.full_scale_g, 0.1, 100.0);
  IN_RANGE(c.acc.saturation_margin_counts, 0, 1000);
  IN_RANGE(c.acc.stuck_count, 0, 100000);
  IN_RANGE(c.acc.max_g, 0.1, 100.0);
  IN_RANGE(c.acc.tilt_deg_per_count, 1e-6, 10.0);
  IN_RANGE(c.temp.adc_bits, 8, 24);
  IN_RANGE(c.temp.C_per_count, 1e-6, 10.0);
  IN_RANGE(c.temp.offset_C, -1000.0, 1000.0);
  IN_RANGE(c.temp.min_C, -273.0, 1000.0);
  IN_RANGE(c.temp.max_C, -273.0, 1000.0);
  FUZZ_CHECK(c.temp.min_C < c.temp.max_C, "temp.min_C %g >= temp.max_C %g", c.temp.min_C, c.temp.max_C);
  IN_RANGE(c.temp.stuck_count, 0, 100000);
  IN_RANGE(c.set_reset.set_settle_us, 0.0, 5000.0);
  IN_RANGE(c.set_reset.reset_settle_us, 0.0, 5000.0);
  IN_RANGE(c.set_reset.cycle_every_frames, 1, 1000);
  IN_RANGE(c.set_reset.offset_filter_tau_s, 0.0, 1e6);
  IN_RANGE(c.set_reset.offset_drift_limit_mG, 0.01, 10000.0);
  FUZZ_CHECK((c.set_reset.set_settle_us + c.set_reset.reset_settle_us) * 1e-3 < 1000.0 / c.frame.rate_Hz,
             "settle times do not fit in a frame");
  FUZZ_CHECK(budget_total_us(c.budget) <= 1e6 / c.frame.rate_Hz, "budgets %g us exceed the %g us frame",
             budget_total_us(c.budget), 1e6 / c.frame.rate_Hz);
  FUZZ_CHECK(c.mag.min_field_G < c.mag.max_field_G, "mag.min_field_G %g >= mag.max_field_G %g", c.mag.min_field_G,
             c.mag.max_field_G);
  FUZZ_CHECK(c.attitude.tilt_sensor == TiltSensorKind::kAccelerometer || c.attitude.tilt_sensor == TiltSensorKind::kTwoAxis,
             "tilt_sensor %d", static_cast<int>(c.attitude.tilt_sensor));
  IN_RANGE(c.attitude.pitch_limit_deg, 10.0, 89.9);
  // The rate windows are O(1) running sums since issue 10 (no 1000-entry ring): up to 60 s, and at
  // least three samples at the frame rate (a slope, not a two-point difference).
  IN_RANGE(c.attitude.heading_rate_window_s, 0.01, 60.0);
  IN_RANGE(c.attitude.dip_rate_window_s, 0.01, 60.0);
  FUZZ_CHECK(c.attitude.heading_rate_window_s * c.frame.rate_Hz >= 3.0, "heading-rate window under 3 samples");
  FUZZ_CHECK(c.attitude.dip_rate_window_s * c.frame.rate_Hz >= 3.0, "dip-rate window under 3 samples");
  IN_RANGE(c.monitor.accel_threshold_g, 0.001, 1.0);
  IN_RANGE(c.monitor.accel_roughness_g, 0.001, 1.0);
  IN_RANGE(c.monitor.accel_average_s, 0.01, 60.0);
  IN_RANGE(c.monitor.turn_rate_threshold_deg_s, 0.01, 100.0);
  IN_RANGE(c.monitor.sustained_turn_rate_deg_s, 0.0, 100.0);
  IN_RANGE(c.monitor.sustained_turn_window_s, 0.1, 600.0);
  IN_RANGE(c.monitor.hold_time_s, 0.0, 600.0);
  IN_RANGE(c.sim.field_total_G, 0.0, 2.0);
  IN_RANGE(c.sim.dip_deg, -90.0, 90.0);
  IN_RANGE(c.sim.declination_deg, -180.0, 180.0);
  IN_RANGE(c.sim.mag_noise_G, 0.0, 0.1);
  IN_RANGE(c.sim.mag_linearity_fs, 0.0, 0.1);
  IN_RANGE(c.sim.mag_hysteresis_fs, 0.0, 0.1);
  IN_RANGE(c.sim.mag_repeatability_fs, 0.0, 0.1);
  IN_RANGE(c.sim.mag_full_scale_G, 0.01, 10.0);
  IN_RANGE(c.sim.bridge_offset_mV, -100.0, 100.0);
  IN_RANGE(c.sim.bridge_offset_tempco_mV_per_C, -10.0, 10.0);
  IN_RANGE(c.sim.amp_offset_mV, -1000.0, 1000.0);
  IN_RANGE(c.sim.sensitivity_tempco_per_C, -0.1, 0.1);
  IN_RANGE(c.sim.sensitivity_mismatch_per_C, -0.1, 0.1);
  IN_RANGE(c.sim.acc_noise_g, 0.0, 1.0);
  IN_RANGE(c.sim.acc_offset_g, -1.0, 1.0);
  IN_RANGE(c.sim.temp_start_C, -55.0, 125.0);
  IN_RANGE(c.sim.temp_rate_C_per_s, -10.0, 10.0);
  FUZZ_CHECK(c.sim.hard_iron_G.size() == 3, "hard_iron_G has %zu values", c.sim.hard_iron_G.size());
  for (double v : c.sim.hard_iron_G) IN_RANGE(v, -2.0, 2.0);
  FUZZ_CHECK(c.sim.soft_iron.size() == 9, "soft_iron has %zu values", c.sim.soft_iron.size());
  for (double v : c.sim.soft_iron) IN_RANGE(v, -1e9, 1e9);
  FUZZ_CHECK(!c.calibration.sensor_id.empty() && c.calibration.sensor_id.size() <= 31, "sensor_id length %zu",
             c.calibration.sensor_id.size());
  FUZZ_CHECK(c.calibration.sensor_id.find('\0') == std::string::npos, "sensor_id holds a NUL");
  FUZZ_CHECK(c.position.source == PositionSource::kNone || c.position.source == PositionSource::kConfig, "source");
  IN_RANGE(c.position.lat_deg, -90.0, 90.0);
  IN_RANGE(c.position.lon_deg, -360.0, 360.0);
  IN_RANGE(c.position.alt_m, -1000.0, 1e6);
  IN_RANGE(c.position.decimal_year, 0.0, 2200.0);
  FUZZ_CHECK(c.position.decimal_year == 0.0 || c.position.decimal_year >= 1900.0, "decimal_year %g",
             c.position.decimal_year);
  FUZZ_CHECK(!c.geomagnetic.model_name.empty() && c.geomagnetic.model_name.find('/') == std::string::npos,
             "model_name '%s'", c.geomagnetic.model_name.c_str());
  IN_RANGE(c.geomagnetic.recompute_distance_m, 1.0, 1e7);
  IN_RANGE(c.geomagnetic.recompute_period_s, 0.01, 86400.0);
  IN_RANGE(c.geomagnetic.field_strength_tolerance_pct, 0.1, 100.0);
  IN_RANGE(c.geomagnetic.dip_tolerance_deg, 0.1, 90.0);
  IN_RANGE(c.geomagnetic.blackout_H_nT, 0.0, 100000.0);
  IN_RANGE(c.geomagnetic.caution_H_nT, 0.0, 100000.0);
  FUZZ_CHECK(c.geomagnetic.blackout_H_nT <= c.geomagnetic.caution_H_nT, "blackout above caution");
  IN_RANGE(c.can.node_id, 1, 255);
  FUZZ_CHECK(c.can.profile == "canaerospace" || c.can.profile == "canfix", "profile '%s'", c.can.profile.c_str());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const ConfigResult result = parse_config(text, kSource);
  if (result.config) {
    FUZZ_CHECK(result.errors.empty(), "a config and %zu errors, first '%s'", result.errors.size(),
               result.errors.front().c_str());
    check_ranges(*result.config);
    return 0;
  }
  FUZZ_CHECK(!result.errors.empty(), "neither a config nor an error");
  for (const std::string& e : result.errors) FUZZ_CHECK(names_key_or_line(e), "error names no key or line: '%s'", e.c_str());
  return 0;
}
