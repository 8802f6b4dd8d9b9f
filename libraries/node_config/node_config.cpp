#include "libraries/node_config/node_config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "libraries/bounded_file/bounded_file.hpp"

namespace strapdown {
namespace {

// Binds the keys of one [section]: each bind records the key as known and checks type and range;
// finish() reports every key nobody bound.
class Section {
 public:
  Section(const toml::table* table, std::string name, std::vector<std::string>& errors)
      : table_(table), name_(std::move(name)), errors_(errors) {}

  void number(const char* key, double& out, double min, double max) {
    const toml::node* node = find(key);
    if (node == nullptr) return;
    double value = 0.0;
    if (auto f = node->as_floating_point()) {
      value = f->get();
    } else if (auto i = node->as_integer()) {
      value = static_cast<double>(i->get());
    } else {
      error(key, "must be a number");
      return;
    }
    if (!std::isfinite(value) || value < min || value > max) {
      range_error(key, value, min, max);
      return;
    }
    out = value;
  }

  template <typename Int>
  void integer(const char* key, Int& out, long long min, long long max) {
    const toml::node* node = find(key);
    if (node == nullptr) return;
    auto i = node->as_integer();
    if (!i) {
      error(key, "must be an integer");
      return;
    }
    const long long value = i->get();
    if (value < min || value > max) {
      range_error(key, static_cast<double>(value), static_cast<double>(min), static_cast<double>(max));
      return;
    }
    out = static_cast<Int>(value);
  }

  void text(const char* key, std::string& out) {
    const toml::node* node = find(key);
    if (node == nullptr) return;
    auto s = node->as_string();
    if (!s) {
      error(key, "must be a string");
      return;
    }
    // TOML allows "\u0000"; every text here ends up as a C string (a path, the sensor identity
    // in the calibration store), which would silently stop at the NUL and mean something else.
    if (s->get().find('\0') != std::string::npos) {
      error(key, "must not contain a NUL byte (\\u0000)");
      return;
    }
    out = s->get();
  }

  void numbers(const char* key, std::vector<double>& out, std::size_t count, double min, double max) {
    const toml::node* node = find(key);
    if (node == nullptr) return;
    auto array = node->as_array();
    if (!array || array->size() != count) {
      error(key, "must be an array of " + std::to_string(count) + " numbers");
      return;
    }
    std::vector<double> values;
    for (const toml::node& element : *array) {
      double value = 0.0;
      if (auto f = element.as_floating_point()) {
        value = f->get();
      } else if (auto i = element.as_integer()) {
        value = static_cast<double>(i->get());
      } else {
        error(key, "must be an array of " + std::to_string(count) + " numbers");
        return;
      }
      if (!std::isfinite(value) || value < min || value > max) {
        range_error(key, value, min, max);
        return;
      }
      values.push_back(value);
    }
    out = values;
  }

  void boolean(const char* key, bool& out) {
    const toml::node* node = find(key);
    if (node == nullptr) return;
    auto b = node->as_boolean();
    if (!b) {
      error(key, "must be true or false");
      return;
    }
    out = b->get();
  }

  // An array of at most `max_count` distinct integers, each in [min, max].
  void integers(const char* key, std::vector<int>& out, std::size_t max_count, int min, int max) {
    const toml::node* node = find(key);
    if (node == nullptr) return;
    auto array = node->as_array();
    if (!array || array->size() > max_count) {
      error(key, "must be an array of at most " + std::to_string(max_count) + " integers");
      return;
    }
    std::vector<int> values;
    for (const toml::node& element : *array) {
      auto i = element.as_integer();
      if (!i) {
        error(key, "must be an array of integers");
        return;
      }
      if (i->get() < min || i->get() > max) {
        range_error(key, static_cast<double>(i->get()), min, max);
        return;
      }
      if (std::find(values.begin(), values.end(), static_cast<int>(i->get())) != values.end()) {
        error(key, "names " + std::to_string(i->get()) + " twice");
        return;
      }
      values.push_back(static_cast<int>(i->get()));
    }
    out = values;
  }

  // A key that an older release had: an error that says what took its place.
  void replaced(const char* key, const char* by) {
    if (find(key) != nullptr) error(key, std::string("is no longer read: use ") + by);
  }

  // A former key that is still honoured through its replacement: true when it is present, and
  // an error when the replacement is set too (two answers to one question).
  bool former(const char* key, const char* replacement) {
    if (find(key) == nullptr) return false;
    if (table_ != nullptr && table_->get(replacement) != nullptr) {
      error(key, std::string("and '") + name_ + "." + replacement + "' are both set: keep " + replacement + " only");
      return false;
    }
    return true;
  }

  template <typename Enum>
  void choice(const char* key, Enum& out, std::initializer_list<std::pair<const char*, Enum>> options) {
    const toml::node* node = find(key);
    if (node == nullptr) return;
    auto s = node->as_string();
    std::string allowed;
    for (const auto& [label, value] : options) {
      allowed += (allowed.empty() ? "" : ", ") + std::string("\"") + label + "\"";
      if (s && s->get() == label) {
        out = value;
        return;
      }
    }
    error(key, "must be one of " + allowed);
  }

  void finish() {
    if (table_ == nullptr) return;
    for (const auto& [key, node] : *table_) {
      if (!known_.contains(std::string(key.str()))) {
        errors_.push_back("unknown key '" + name_ + "." + std::string(key.str()) + "'");
      }
    }
  }

 private:
  const toml::node* find(const char* key) {
    known_.insert(key);
    return table_ == nullptr ? nullptr : table_->get(key);
  }
  void error(const char* key, const std::string& what) {
    errors_.push_back("key '" + name_ + "." + key + "' " + what);
  }
  void range_error(const char* key, double value, double min, double max) {
    std::ostringstream message;
    message << "key '" << name_ << "." << key << "' = " << value << " is out of range [" << min
            << ", " << max << "]";
    errors_.push_back(message.str());
  }

  const toml::table* table_;
  std::string name_;
  std::vector<std::string>& errors_;
  std::set<std::string> known_;
};

void bind_all(const toml::table& root, NodeConfig& c, std::vector<std::string>& errors) {
  std::set<std::string> sections;
  auto section = [&](const char* name) {
    sections.insert(name);
    const toml::node* node = root.get(name);
    if (node != nullptr && !node->is_table()) {
      errors.push_back("key '" + std::string(name) + "' must be a table ([" + name + "])");
      return Section(nullptr, name, errors);
    }
    return Section(node == nullptr ? nullptr : node->as_table(), name, errors);
  };
  constexpr double kBig = 1e9;
  {
    Section s = section("frame");
    s.number("rate_Hz", c.frame.rate_Hz, 1.0, 1000.0);
    s.integer("output_divisor", c.frame.output_divisor, 1, 1000);
    s.finish();
  }
  {
    Section s = section("budget");
    s.number("set_reset_sequencer_us", c.budget.set_reset_sequencer_us, 1.0, 1e6);
    s.number("sensor_acquisition_us", c.budget.sensor_acquisition_us, 1.0, 1e6);
    s.number("attitude_heading_us", c.budget.attitude_heading_us, 1.0, 1e6);
    s.number("accel_monitor_us", c.budget.accel_monitor_us, 1.0, 1e6);
    s.number("output_us", c.budget.output_us, 1.0, 1e6);
    s.number("geomagnetic_monitor_us", c.budget.geomagnetic_monitor_us, 1.0, 1e6);
    s.number("calibration_store_us", c.budget.calibration_store_us, 1.0, 1e6);
    s.number("status_us", c.budget.status_us, 1.0, 1e6);
    s.number("can_node_services_us", c.budget.can_node_services_us, 1.0, 1e6);
    s.number("can_calibration_us", c.budget.can_calibration_us, 1.0, 1e6);
    s.number("service_heartbeat_us", c.budget.service_heartbeat_us, 1.0, 1e6);
    s.number("ahrs_us", c.budget.ahrs_us, 1.0, 1e6);
    s.finish();
  }
  {
    Section s = section("mag");
    s.integer("adc_bits", c.mag.adc_bits, 8, 24);
    s.number("adc_ref_V", c.mag.adc_ref_V, 1e-3, 10.0);
    s.number("sensitivity_mV_per_V_per_G", c.mag.sensitivity_mV_per_V_per_G, 1e-3, 100.0);
    s.number("bridge_supply_V", c.mag.bridge_supply_V, 0.1, 30.0);
    s.number("amp_gain", c.mag.amp_gain, 1e-3, 1e5);
    s.integer("saturation_margin_counts", c.mag.saturation_margin_counts, 0, 1000);
    s.integer("stuck_count", c.mag.stuck_count, 0, 100000);
    s.number("max_field_G", c.mag.max_field_G, 0.01, 100.0);
    s.number("min_field_G", c.mag.min_field_G, 0.0, 10.0);
    s.number("sensitivity_tempco_per_C", c.mag.sensitivity_tempco_per_C, -0.1, 0.1);
    s.number("reference_temp_C", c.mag.reference_temp_C, -100.0, 200.0);
    s.finish();
  }
  {
    Section s = section("acc");
    s.integer("adc_bits", c.acc.adc_bits, 8, 24);
    s.number("full_scale_g", c.acc.full_scale_g, 0.1, 100.0);
    s.integer("saturation_margin_counts", c.acc.saturation_margin_counts, 0, 1000);
    s.integer("stuck_count", c.acc.stuck_count, 0, 100000);
    s.number("max_g", c.acc.max_g, 0.1, 100.0);
    s.number("tilt_deg_per_count", c.acc.tilt_deg_per_count, 1e-6, 10.0);
    s.finish();
  }
  {
    Section s = section("temp");
    s.integer("adc_bits", c.temp.adc_bits, 8, 24);
    s.number("C_per_count", c.temp.C_per_count, 1e-6, 10.0);
    s.number("offset_C", c.temp.offset_C, -1000.0, 1000.0);
    s.number("min_C", c.temp.min_C, -273.0, 1000.0);
    s.number("max_C", c.temp.max_C, -273.0, 1000.0);
    s.integer("stuck_count", c.temp.stuck_count, 0, 100000);
    s.finish();
  }
  {
    Section s = section("gyro");
    s.boolean("present", c.gyro.present);
    s.integer("adc_bits", c.gyro.adc_bits, 8, 24);
    s.number("full_scale_dps", c.gyro.full_scale_dps, 1.0, 10000.0);
    s.integer("saturation_margin_counts", c.gyro.saturation_margin_counts, 0, 1000);
    s.integer("stuck_count", c.gyro.stuck_count, 0, 100000);
    s.number("max_dps", c.gyro.max_dps, 1.0, 10000.0);
    s.finish();
  }
  {
    Section s = section("set_reset");
    s.number("set_settle_us", c.set_reset.set_settle_us, 0.0, 5000.0);
    s.number("reset_settle_us", c.set_reset.reset_settle_us, 0.0, 5000.0);
    s.integer("cycle_every_frames", c.set_reset.cycle_every_frames, 1, 1000);
    // The former key, a period in ms (one frame or less meant every frame), is still honoured as
    // the nearest whole number of frames: an installed config of an older release keeps working.
    if (s.former("cycle_period_ms", "cycle_every_frames")) {
      double period_ms = 0.0;
      s.number("cycle_period_ms", period_ms, 0.0, 1e6);
      const double frames = std::round(period_ms * c.frame.rate_Hz / 1000.0);
      c.set_reset.cycle_every_frames = static_cast<int>(std::clamp(frames, 1.0, 1000.0));
    }
    s.number("offset_filter_tau_s", c.set_reset.offset_filter_tau_s, 0.0, 1e6);
    s.number("offset_drift_limit_mG", c.set_reset.offset_drift_limit_mG, 0.01, 10000.0);
    s.finish();
  }
  {
    Section s = section("attitude");
    s.choice("tilt_sensor", c.attitude.tilt_sensor,
             {{"accelerometer", TiltSensorKind::kAccelerometer}, {"two_axis", TiltSensorKind::kTwoAxis}});
    s.number("pitch_limit_deg", c.attitude.pitch_limit_deg, 10.0, 89.9);
    s.number("filter_tau_s", c.attitude.filter_tau_s, 0.0, 10.0);
    s.number("heading_rate_window_s", c.attitude.heading_rate_window_s, 0.01, 60.0);
    s.number("dip_rate_window_s", c.attitude.dip_rate_window_s, 0.01, 60.0);
    s.number("max_sample_gap_s", c.attitude.max_sample_gap_s, 1e-4, 3600.0);
    s.finish();
  }
  {
    Section s = section("monitor");
    s.number("accel_threshold_g", c.monitor.accel_threshold_g, 0.001, 1.0);
    s.number("accel_roughness_g", c.monitor.accel_roughness_g, 0.001, 1.0);
    s.number("accel_average_s", c.monitor.accel_average_s, 0.01, 60.0);
    s.number("turn_rate_threshold_deg_s", c.monitor.turn_rate_threshold_deg_s, 0.01, 100.0);
    s.number("dip_rate_threshold_deg_s", c.monitor.dip_rate_threshold_deg_s, 0.01, 1000.0);
    s.number("sustained_turn_rate_deg_s", c.monitor.sustained_turn_rate_deg_s, 0.0, 100.0);
    s.number("sustained_turn_window_s", c.monitor.sustained_turn_window_s, 0.1, 600.0);
    s.number("hold_time_s", c.monitor.hold_time_s, 0.0, 600.0);
    s.finish();
  }
  {
    Section s = section("ahrs");
    s.choice("filter", c.ahrs.filter, {{"mekf", AhrsFilterKind::kMekf}, {"mahony", AhrsFilterKind::kMahony}});
    s.number("airspeed_kt", c.ahrs.airspeed_kt, 0.0, 1000.0);
    s.number("max_airspeed_kt", c.ahrs.max_airspeed_kt, 30.0, 1000.0);
    s.number("align_time_s", c.ahrs.align_time_s, 0.0, 600.0);
    s.number("free_heading_limit_s", c.ahrs.free_heading_limit_s, 0.0, 86400.0);
    s.number("free_attitude_limit_s", c.ahrs.free_attitude_limit_s, 0.0, 86400.0);
    s.number("heading_sigma_limit_deg", c.ahrs.heading_sigma_limit_deg, 0.1, 180.0);
    s.number("tilt_sigma_limit_deg", c.ahrs.tilt_sigma_limit_deg, 0.1, 90.0);
    s.number("accel_tolerance_g", c.ahrs.accel_tolerance_g, 0.001, 1.0);
    s.number("turn_rate_tolerance_deg_s", c.ahrs.turn_rate_tolerance_deg_s, 0.01, 100.0);
    s.number("max_gap_s", c.ahrs.max_gap_s, 0.001, 10.0);
    s.number("gyro_noise_dps_rt_Hz", c.ahrs.gyro_noise_dps_rt_Hz, 1e-6, 10.0);
    s.number("gyro_bias_drift_dps_per_rt_s", c.ahrs.gyro_bias_drift_dps_per_rt_s, 1e-7, 10.0);
    s.number("gyro_bias_initial_dps", c.ahrs.gyro_bias_initial_dps, 1e-3, 100.0);
    s.finish();
  }
  {
    Section s = section("sim");
    s.number("field_total_G", c.sim.field_total_G, 0.0, 2.0);
    s.number("dip_deg", c.sim.dip_deg, -90.0, 90.0);
    s.number("declination_deg", c.sim.declination_deg, -180.0, 180.0);
    s.integer("seed", c.sim.seed, 0, 4294967295LL);
    s.number("mag_noise_G", c.sim.mag_noise_G, 0.0, 0.1);
    s.number("mag_linearity_fs", c.sim.mag_linearity_fs, 0.0, 0.1);
    s.number("mag_hysteresis_fs", c.sim.mag_hysteresis_fs, 0.0, 0.1);
    s.number("mag_repeatability_fs", c.sim.mag_repeatability_fs, 0.0, 0.1);
    s.number("mag_full_scale_G", c.sim.mag_full_scale_G, 0.01, 10.0);
    s.number("bridge_offset_mV", c.sim.bridge_offset_mV, -100.0, 100.0);
    s.number("bridge_offset_tempco_mV_per_C", c.sim.bridge_offset_tempco_mV_per_C, -10.0, 10.0);
    s.number("amp_offset_mV", c.sim.amp_offset_mV, -1000.0, 1000.0);
    s.number("sensitivity_tempco_per_C", c.sim.sensitivity_tempco_per_C, -0.1, 0.1);
    s.number("sensitivity_mismatch_per_C", c.sim.sensitivity_mismatch_per_C, -0.1, 0.1);
    s.number("acc_noise_g", c.sim.acc_noise_g, 0.0, 1.0);
    s.number("acc_offset_g", c.sim.acc_offset_g, -1.0, 1.0);
    s.number("temp_start_C", c.sim.temp_start_C, -55.0, 125.0);
    s.number("temp_rate_C_per_s", c.sim.temp_rate_C_per_s, -10.0, 10.0);
    s.numbers("hard_iron_G", c.sim.hard_iron_G, 3, -2.0, 2.0);
    s.numbers("soft_iron", c.sim.soft_iron, 9, -kBig, kBig);
    s.numbers("gyro_bias_dps", c.sim.gyro_bias_dps, 3, -100.0, 100.0);
    s.number("gyro_bias_tempco_dps_per_C", c.sim.gyro_bias_tempco_dps_per_C, -1.0, 1.0);
    s.number("gyro_scale_error", c.sim.gyro_scale_error, -0.5, 0.5);
    s.number("gyro_misalignment_deg", c.sim.gyro_misalignment_deg, -10.0, 10.0);
    s.number("gyro_noise_dps_rt_Hz", c.sim.gyro_noise_dps_rt_Hz, 0.0, 10.0);
    s.number("vibration_g", c.sim.vibration_g, 0.0, 10.0);
    s.number("vibration_dps", c.sim.vibration_dps, 0.0, 100.0);
    s.number("vibration_rpm", c.sim.vibration_rpm, 0.0, 20000.0);
    s.integer("vibration_blades", c.sim.vibration_blades, 1, 8);
    s.finish();
  }
  {
    Section s = section("paths");
    s.text("calibration_file", c.paths.calibration_file);
    s.text("can_log_file", c.paths.can_log_file);
    s.finish();
  }
  {
    Section s = section("calibration");
    s.text("sensor_id", c.calibration.sensor_id);
    s.finish();
    if (c.calibration.sensor_id.empty() || c.calibration.sensor_id.size() > 31) {
      errors.push_back("key 'calibration.sensor_id' must be 1 to 31 characters");
    }
  }
  {
    Section s = section("position");
    s.choice("source", c.position.source, {{"none", PositionSource::kNone}, {"config", PositionSource::kConfig}});
    s.number("lat_deg", c.position.lat_deg, -90.0, 90.0);
    s.number("lon_deg", c.position.lon_deg, -360.0, 360.0);
    s.number("alt_m", c.position.alt_m, -1000.0, 1e6);
    s.number("decimal_year", c.position.decimal_year, 0.0, 2200.0);
    s.finish();
  }
  {
    Section s = section("geomagnetic");
    s.text("model_name", c.geomagnetic.model_name);
    s.text("model_path", c.geomagnetic.model_path);
    s.number("recompute_distance_m", c.geomagnetic.recompute_distance_m, 1.0, 1e7);
    s.number("recompute_period_s", c.geomagnetic.recompute_period_s, 0.01, 86400.0);
    s.number("field_strength_tolerance_pct", c.geomagnetic.field_strength_tolerance_pct, 0.1, 100.0);
    s.number("dip_tolerance_deg", c.geomagnetic.dip_tolerance_deg, 0.1, 90.0);
    s.number("blackout_H_nT", c.geomagnetic.blackout_H_nT, 0.0, 100000.0);
    s.number("caution_H_nT", c.geomagnetic.caution_H_nT, 0.0, 100000.0);
    s.finish();
  }
  {
    Section s = section("can");
    s.integer("node_id", c.can.node_id, 1, 255);
    s.choice<std::string>("profile", c.can.profile, {{"canaerospace", "canaerospace"}, {"canfix", "canfix"}});
    s.integer("bitrate_bps", c.can.bitrate_bps, 10000, 1000000);
    s.number("max_bus_share_pct", c.can.max_bus_share_pct, 0.1, 100.0);
    s.finish();
  }
  {
    Section s = section("realtime");
    s.integer("fifo_priority", c.realtime.fifo_priority, 0, 99);
    s.integers("cpu_affinity", c.realtime.cpu_affinity, 64, 0, 1023);
    s.boolean("lock_memory", c.realtime.lock_memory);
    s.integer("prefault_stack_kB", c.realtime.prefault_stack_kB, 0, 4096);
    s.finish();
  }
  {
    Section s = section("sensors");
    s.text("source", c.sensors.source);
    s.finish();
    const std::string& source = c.sensors.source;
    if (source.rfind("sim:", 0) != 0 && source.rfind("replay:", 0) != 0 && source.rfind("iio:", 0) != 0 &&
        source.rfind("bridge:", 0) != 0) {
      errors.push_back(
          "key 'sensors.source' must be sim:PROFILE, replay:FILE, iio:MAG,ACC[,GYRO] or "
          "bridge:ADC[,STRAP][;iio:ACC[,GYRO]]");
    }
  }
  {
    Section s = section("iio");
    s.text("sysfs_root", c.iio.sysfs_root);
    s.numbers("mag_rotation", c.iio.mag_rotation, 9, -1.0, 1.0);
    s.numbers("acc_rotation", c.iio.acc_rotation, 9, -1.0, 1.0);
    s.numbers("gyro_rotation", c.iio.gyro_rotation, 9, -1.0, 1.0);
    s.number("reopen_period_s", c.iio.reopen_period_s, 0.01, 3600.0);
    s.text("mag_buffer_trigger", c.iio.mag_buffer_trigger);
    s.text("acc_buffer_trigger", c.iio.acc_buffer_trigger);
    s.text("gyro_buffer_trigger", c.iio.gyro_buffer_trigger);
    s.text("dev_root", c.iio.dev_root);
    s.number("buffer_max_age_s", c.iio.buffer_max_age_s, 0.0, 1.0);
    s.finish();
    if (c.iio.sysfs_root.empty()) errors.push_back("key 'iio.sysfs_root' must not be empty");
    if (c.iio.dev_root.empty()) errors.push_back("key 'iio.dev_root' must not be empty");
    const std::pair<const char*, const std::vector<double>*> rotations[] = {
        {"mag_rotation", &c.iio.mag_rotation}, {"acc_rotation", &c.iio.acc_rotation},
        {"gyro_rotation", &c.iio.gyro_rotation}};
    for (const auto& [key, matrix] : rotations) {
      const std::string problem = rotation_problem(*matrix);
      if (!problem.empty()) errors.push_back("key 'iio." + std::string(key) + "' is not a rotation: " + problem);
    }
  }
  {
    Section s = section("bridge");
    s.text("adc", c.bridge.adc);
    s.text("x_channel", c.bridge.x_channel);
    s.text("y_channel", c.bridge.y_channel);
    s.text("z_channel", c.bridge.z_channel);
    s.numbers("sensitivity_V_per_G", c.bridge.sensitivity_V_per_G, 3, -1000.0, 1000.0);
    s.numbers("offset_V", c.bridge.offset_V, 3, -100.0, 100.0);
    s.text("acc", c.bridge.acc);
    s.text("gyro", c.bridge.gyro);
    s.text("strap_chip", c.bridge.strap_chip);
    s.integer("strap_set_line", c.bridge.strap_set_line, 0, 65535);
    s.integer("strap_reset_line", c.bridge.strap_reset_line, -1, 65535);
    s.integer("strap_set_level", c.bridge.strap_set_level, 0, 1);
    s.integer("strap_reset_level", c.bridge.strap_reset_level, 0, 1);
    s.finish();
    for (double v : c.bridge.sensitivity_V_per_G) {
      // A zero would divide; below 1 uV/G no ADC resolves a field.
      if (std::abs(v) < 1e-6) {
        errors.push_back("key 'bridge.sensitivity_V_per_G' must not hold a zero (at least 1e-6 V/G in magnitude)");
        break;
      }
    }
    for (const auto& [key, channel] : {std::pair{"x_channel", &c.bridge.x_channel},
                                       std::pair{"y_channel", &c.bridge.y_channel},
                                       std::pair{"z_channel", &c.bridge.z_channel}}) {
      if (channel->rfind("voltage", 0) != 0 || channel->find_first_of("/ ") != std::string::npos) {
        errors.push_back("key 'bridge." + std::string(key) +
                         "' must be an IIO voltage channel, \"voltageN\" or \"voltageN-voltageM\" (not '" + *channel +
                         "')");
      }
    }
    if (c.bridge.x_channel == c.bridge.y_channel || c.bridge.y_channel == c.bridge.z_channel ||
        c.bridge.x_channel == c.bridge.z_channel) {
      errors.push_back("keys 'bridge.x_channel', 'bridge.y_channel', 'bridge.z_channel' must be three different channels");
    }
    if (c.bridge.strap_reset_line < 0 && c.bridge.strap_set_level == c.bridge.strap_reset_level) {
      errors.push_back("keys 'bridge.strap_set_level' and 'bridge.strap_reset_level' must differ with one strap line "
                       "(bridge.strap_reset_line = -1): the edge between them is the pulse");
    }
    if (c.bridge.strap_reset_line == c.bridge.strap_set_line) {
      errors.push_back("keys 'bridge.strap_set_line' and 'bridge.strap_reset_line' must differ (-1: one line)");
    }
    if (c.bridge.strap_chip.empty()) errors.push_back("key 'bridge.strap_chip' must not be empty");
  }
  for (const auto& [key, node] : root) {
    if (!sections.contains(std::string(key.str()))) {
      errors.push_back("unknown key '" + std::string(key.str()) + "'");
    }
  }
  // Cross-key rules: each names the keys involved.
  if (c.temp.min_C >= c.temp.max_C) errors.push_back("key 'temp.min_C' must be below 'temp.max_C'");
  // The field gate passes |H| in [min, max]: an empty band means a heading that is never valid.
  if (c.mag.min_field_G >= c.mag.max_field_G) {
    std::ostringstream m;
    m << "key 'mag.min_field_G' = " << c.mag.min_field_G << " must be below 'mag.max_field_G' = " << c.mag.max_field_G
      << " (no field would ever be accepted)";
    errors.push_back(m.str());
  }
  if (c.ahrs.max_gap_s * c.frame.rate_Hz < 1.0) {
    errors.push_back("key 'ahrs.max_gap_s' must hold at least one frame at 'frame.rate_Hz'");
  }
  if (c.gyro.max_dps > c.gyro.full_scale_dps) {
    errors.push_back("key 'gyro.max_dps' must not exceed 'gyro.full_scale_dps'");
  }
  if (c.position.decimal_year != 0.0 && c.position.decimal_year < 1900.0) {
    errors.push_back("key 'position.decimal_year' must be 0 (the date at start-up) or a year from 1900");
  }
  if (c.geomagnetic.blackout_H_nT > c.geomagnetic.caution_H_nT) {
    errors.push_back("key 'geomagnetic.blackout_H_nT' must not exceed 'geomagnetic.caution_H_nT'");
  }
  if (c.geomagnetic.model_name.empty() || c.geomagnetic.model_name.find('/') != std::string::npos) {
    errors.push_back("key 'geomagnetic.model_name' must be a model name (no folder; use geomagnetic.model_path)");
  }
  const double frame_period_ms = 1000.0 / c.frame.rate_Hz;
  // The filters' delay (2 tau) must be over before a quiet gate counts, or the first "valid"
  // samples after a turn would still carry the turn.
  if (c.monitor.hold_time_s < 2.0 * c.attitude.filter_tau_s) {
    errors.push_back("key 'monitor.hold_time_s' must be at least 2 x 'attitude.filter_tau_s' (the filters' delay)");
  }
  if (std::min(c.attitude.heading_rate_window_s, c.attitude.dip_rate_window_s) < 2.0 * c.attitude.filter_tau_s) {
    errors.push_back("keys 'attitude.heading_rate_window_s' and 'attitude.dip_rate_window_s' must be at least "
                     "2 x 'attitude.filter_tau_s' (the filters' delay)");
  }
  for (std::string& e : rate_errors(c, c.frame.rate_Hz)) errors.push_back(std::move(e));
  if ((c.set_reset.set_settle_us + c.set_reset.reset_settle_us) * 1e-3 >= frame_period_ms) {
    errors.push_back("keys 'set_reset.set_settle_us' + 'set_reset.reset_settle_us' must fit in one frame");
  }
  // Every task can run in the same minor frame (`run` with CAN under systemd has all of them), so
  // the budgets together must fit in one period, or a frame on budget is still a late frame.
  const double budget_sum_us = budget_total_us(c.budget);
  if (budget_sum_us > frame_period_ms * 1e3) {
    std::ostringstream m;
    m << "keys 'budget.*_us' add up to " << budget_sum_us << " us, more than one frame (" << frame_period_ms * 1e3
      << " us at 'frame.rate_Hz' = " << c.frame.rate_Hz << "): lower the rate or the budgets";
    errors.push_back(m.str());
  }
}

}  // namespace

ConfigResult parse_config(const std::string& toml_text, const std::string& source_name) {
  ConfigResult result;
  toml::table root;
  try {
    root = toml::parse(toml_text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream message;
    message << source_name << ":" << e.source().begin.line << ":" << e.source().begin.column
            << ": " << e.description();
    result.errors.push_back(message.str());
    return result;
  }
  NodeConfig config;
  bind_all(root, config, result.errors);
  if (result.errors.empty()) result.config = config;
  return result;
}

std::string rotation_problem(const std::vector<double>& m) {
  if (m.size() != 9) return "it must have 9 elements (row-major 3x3)";
  constexpr double kTolerance = 1e-6;
  // Rows of a rotation are unit vectors at right angles to each other (R R^T = I) ...
  double worst = 0.0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double dot = 0.0;
      for (int k = 0; k < 3; ++k) dot += m[3 * i + k] * m[3 * j + k];
      worst = std::max(worst, std::abs(dot - (i == j ? 1.0 : 0.0)));
    }
  }
  if (worst > kTolerance) {
    std::ostringstream out;
    out << "its rows are not orthonormal (R R^T differs from the identity by " << worst
        << "); write exact 0, 1, -1 or cos/sin to at least 7 digits";
    return out.str();
  }
  // ... and keep handedness: determinant +1, not -1 (a mirror, e.g. one axis negated).
  const double det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
                     m[2] * (m[3] * m[7] - m[4] * m[6]);
  if (det < 0.0) return "its determinant is -1 (a reflection: an odd number of axes negated or swapped)";
  return {};
}

double budget_total_us(const BudgetConfig& b) {
  return b.set_reset_sequencer_us + b.sensor_acquisition_us + b.attitude_heading_us + b.accel_monitor_us + b.ahrs_us +
         b.output_us + b.geomagnetic_monitor_us + b.calibration_store_us + b.status_us + b.can_node_services_us +
         b.can_calibration_us + b.service_heartbeat_us;
}

ConfigResult load_config_file(const std::string& path) {
  std::string error;
  const std::optional<std::string> text = read_bounded_file(path, kMaxConfigBytes, "config file", error);
  if (!text) {
    ConfigResult result;
    result.errors.push_back(error);
    return result;
  }
  return parse_config(*text, path);
}

std::vector<std::string> rate_errors(const NodeConfig& c, double rate_Hz) {
  std::vector<std::string> errors;
  if (!(rate_Hz > 0.0) || !std::isfinite(rate_Hz)) {
    errors.push_back("the sample rate is not known (fewer than two samples, or time stamps that do not advance)");
    return errors;
  }
  char rate_text[64];
  std::snprintf(rate_text, sizeof rate_text, "%.6g Hz", rate_Hz);
  const double period_s = 1.0 / rate_Hz;
  // A slope needs samples to be a slope: fewer than this many in the window is a two-point
  // difference again, with all its noise.
  constexpr double kMinSamplesPerWindow = 3.0;
  for (const auto& [key, window_s] : {std::pair{"attitude.heading_rate_window_s", c.attitude.heading_rate_window_s},
                                      std::pair{"attitude.dip_rate_window_s", c.attitude.dip_rate_window_s},
                                      std::pair{"monitor.sustained_turn_window_s", c.monitor.sustained_turn_window_s}}) {
    if (window_s * rate_Hz < kMinSamplesPerWindow) {
      std::ostringstream m;
      m << "key '" << key << "' = " << window_s << " s holds fewer than " << kMinSamplesPerWindow << " samples at "
        << rate_text << " (needs >= " << kMinSamplesPerWindow * period_s << " s)";
      errors.push_back(m.str());
    }
  }
  // Every ordinary step (with 50 % jitter) must be shorter than a gap, or every sample restarts.
  if (c.attitude.max_sample_gap_s < 1.5 * period_s) {
    std::ostringstream m;
    m << "key 'attitude.max_sample_gap_s' = " << c.attitude.max_sample_gap_s << " s is shorter than 1.5 sample periods at "
      << rate_text << " (needs >= " << 1.5 * period_s << " s)";
    errors.push_back(m.str());
  }
  if (c.monitor.hold_time_s > 0.0 && c.monitor.hold_time_s < 2.0 * period_s) {
    std::ostringstream m;
    m << "key 'monitor.hold_time_s' = " << c.monitor.hold_time_s << " s is shorter than two samples at " << rate_text
      << " (needs 0 or >= " << 2.0 * period_s << " s)";
    errors.push_back(m.str());
  }
  if (c.attitude.max_sample_gap_s >= std::min(c.attitude.heading_rate_window_s, c.attitude.dip_rate_window_s)) {
    errors.push_back("key 'attitude.max_sample_gap_s' must be shorter than 'attitude.heading_rate_window_s' and "
                     "'attitude.dip_rate_window_s' (a window must never span a gap)");
  }
  if (c.monitor.sustained_turn_rate_deg_s > 0.0 && c.monitor.sustained_turn_window_s <= c.attitude.heading_rate_window_s) {
    errors.push_back("key 'monitor.sustained_turn_window_s' must be longer than 'attitude.heading_rate_window_s' (the "
                     "gentle-turn slope sees what the turn gate's rate is too noisy to see)");
  }
  return errors;
}

double rate_from_time_stamps_Hz(const std::vector<std::int64_t>& time_ns) {
  if (time_ns.size() < 2) return 0.0;
  std::vector<std::int64_t> steps;
  steps.reserve(time_ns.size() - 1);
  for (std::size_t i = 1; i < time_ns.size(); ++i) steps.push_back(time_ns[i] - time_ns[i - 1]);
  const auto middle = steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2);
  std::nth_element(steps.begin(), middle, steps.end());
  return *middle > 0 ? 1e9 / static_cast<double>(*middle) : 0.0;
}

double mag_volts_per_count(const MagConfig& mag) {
  return 2.0 * mag.adc_ref_V / std::ldexp(1.0, mag.adc_bits);
}
double mag_volts_per_gauss(const MagConfig& mag) {
  return mag.sensitivity_mV_per_V_per_G * 1e-3 * mag.bridge_supply_V * mag.amp_gain;
}
double mag_counts_per_gauss(const MagConfig& mag) { return mag_volts_per_gauss(mag) / mag_volts_per_count(mag); }
double acc_g_per_count(const AccConfig& acc) { return 2.0 * acc.full_scale_g / std::ldexp(1.0, acc.adc_bits); }
double gyro_dps_per_count(const GyroConfig& gyro) { return 2.0 * gyro.full_scale_dps / std::ldexp(1.0, gyro.adc_bits); }

}  // namespace strapdown
