// The node's configuration: every rate, budget, threshold, sensor constant and path.
// Defaults live here (the member initialisers) and are restated, with units, in
// config/strapdown.toml; a test keeps the two equal.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace strapdown {

enum class TiltSensorKind { kAccelerometer, kTwoAxis };

struct FrameConfig {
  double rate_Hz = 100.0;          // minor frames per second
  int output_divisor = 2;          // publish every Nth frame (50 Hz at the default rate)
  bool operator==(const FrameConfig&) const = default;
};

struct BudgetConfig {              // execution-time budget per task of the executive, microseconds
  double set_reset_sequencer_us = 400.0;  // includes the two strap settle waits
  double sensor_acquisition_us = 100.0;
  double attitude_heading_us = 100.0;
  double accel_monitor_us = 50.0;
  double ahrs_us = 50.0;                  // ahrs: one filter update (measured well under 1 us)
  double output_us = 2000.0;              // output_publisher: every sink together (CAN frames too)
  double geomagnetic_monitor_us = 100.0;  // one model evaluation (WMM, degree 12) fits with margin
  double calibration_store_us = 20.0;     // the between-frames swap: a flag test and an index flip
  double status_us = 50.0;                // gathering the counters into the status message
  double can_node_services_us = 2000.0;   // up to 64 received frames handled, answers sent
  double can_calibration_us = 500.0;      // offering one sample: one pass over <= 600 held ones
  double service_heartbeat_us = 100.0;    // one sd_notify datagram (socket, sendmsg, close)
  bool operator==(const BudgetConfig&) const = default;
};

struct MagConfig {                 // MR bridge, amplifier and ADC
  int adc_bits = 12;
  double adc_ref_V = 0.512;        // bipolar ADC input span +/- adc_ref_V
  double sensitivity_mV_per_V_per_G = 1.0;  // bridge sensitivity (HMC1021-class)
  double bridge_supply_V = 5.0;
  double amp_gain = 128.0;         // amplifier gain: 0.64 V/G at the ADC, +/-800 mG full scale
  int saturation_margin_counts = 2;  // a count this close to a rail is saturated
  int stuck_count = 50;            // the same count this many times in a row is stuck
  double max_field_G = 1.0;        // |field| beyond this is not the Earth's (plus installation)
  double min_field_G = 0.1;        // |field| below this is not the Earth's either (it is >= 0.22 G
                                   // everywhere): a dead bridge or Vset = Vreset reads as zero
  // MR sensitivity falls with temperature (about -0.3 %/degC) on all axes alike; the ratio used
  // for heading cancels it, but the field strength (disturbance monitor) needs it corrected.
  double sensitivity_tempco_per_C = -0.003;
  double reference_temp_C = 20.0;  // temperature at which sensitivity_mV_per_V_per_G holds
  bool operator==(const MagConfig&) const = default;
};

struct AccConfig {                 // accelerometer (or 2-axis tilt sensor) and its ADC
  int adc_bits = 16;
  double full_scale_g = 2.0;       // +/- full scale
  int saturation_margin_counts = 2;
  int stuck_count = 50;
  double max_g = 1.95;             // |specific force| beyond this is out of range
  double tilt_deg_per_count = 0.01;  // 2-axis tilt sensor scale (tilt_sensor = "two_axis")
  bool operator==(const AccConfig&) const = default;
};

struct GyroConfig {                // rate gyro (optional): body FRD, right-handed about each axis
  bool present = false;            // a gyro is fitted: acquisition reads it and the AHRS runs
  int adc_bits = 16;
  double full_scale_dps = 250.0;   // +/- full scale, deg/s (a common MEMS range)
  int saturation_margin_counts = 2;
  int stuck_count = 50;            // every axis the same count this many times in a row: stuck
  double max_dps = 245.0;          // |rate| on an axis beyond this: out of range (near full scale)
  bool operator==(const GyroConfig&) const = default;
};

struct TempConfig {
  int adc_bits = 12;
  double C_per_count = 0.0625;     // TMP-style sensor: 1/16 degC per count
  double offset_C = 0.0;
  double min_C = -55.0;
  double max_C = 125.0;
  int stuck_count = 0;             // 0 = temperature legitimately holds still; no stuck check
  bool operator==(const TempConfig&) const = default;
};

struct SetResetConfig {
  double set_settle_us = 50.0;     // wait after the SET pulse before converting
  double reset_settle_us = 50.0;   // wait after the RESET pulse before converting
  int cycle_every_frames = 1;      // a full set/reset cycle every Nth frame; the frames between
                                   // read once (strap SET) and subtract the tracked offset
  double offset_filter_tau_s = 5.0;   // low-pass time constant of the tracked offset
  double offset_drift_limit_mG = 30.0;  // |offset - start-up offset| beyond this: sensor fault
  bool operator==(const SetResetConfig&) const = default;
};

struct AttitudeConfig {
  TiltSensorKind tilt_sensor = TiltSensorKind::kAccelerometer;
  double pitch_limit_deg = 80.0;   // beyond this |pitch| the heading is flagged invalid
  // Each of the two low-pass stages applied to the calibrated field and specific force before
  // tilt, heading, |a| and dip (a critically damped pair: -40 dB/decade, delay 2 tau). Averages
  // sensor noise and engine vibration; 0 = per-sample (no filtering).
  double filter_tau_s = 0.1;
  // Heading rate: an exponentially weighted least-squares slope with a time
  // constant of half this window (the same delay as a plain window of this length); known only
  // once this much time of samples has come in since the last (re)start.
  double heading_rate_window_s = 0.8;
  // The dip rate alike, over a shorter window: it guards the roll-in, where every tenth of a
  // second unflagged is bank the accelerometer cannot see.
  double dip_rate_window_s = 0.4;
  double max_sample_gap_s = 0.25;   // a longer step between samples restarts filters and rates
  bool operator==(const AttitudeConfig&) const = default;
};

struct MonitorConfig {
  double accel_threshold_g = 0.03;       // | mean |a| - 1 g | above this: tilt reference corrupted
  double accel_roughness_g = 0.025;      // rms of |a| about its mean above this: rough air, corrupted too
  double accel_average_s = 1.0;          // the mean and rms of |a|: exponential window of this length, s
  double turn_rate_threshold_deg_s = 1.5;  // |heading rate| above this: turning
  double dip_rate_threshold_deg_s = 2.0;  // |measured dip rate| above this: the accelerometer is no vertical
  double sustained_turn_rate_deg_s = 0.15;  // |heading slope over the window below| above this (and its noise): a gentle turn; 0 = off
  double sustained_turn_window_s = 5.0;    // that slope's window, s
  double hold_time_s = 2.0;              // every gate quiet this long before valid again
  bool operator==(const MonitorConfig&) const = default;
};

enum class AhrsFilterKind { kMekf, kMahony };

struct AhrsConfig {                // components/ahrs: runs when a gyro is present (gyro.present)
  AhrsFilterKind filter = AhrsFilterKind::kMekf;  // chosen by measurement (components/ahrs/README.md)
  double airspeed_kt = 0.0;        // true airspeed for the centripetal correction; 0 = unknown
  double max_airspeed_kt = 200.0;  // without an airspeed: the fastest a turn can be flown, for its worst tilt
  double align_time_s = 10.0;      // gravity-aided this long after start (or a fault) before valid
  double free_heading_limit_s = 180.0;   // heading free on the gyro longer than this: invalid
  double free_attitude_limit_s = 300.0;  // attitude without a gravity reference longer: invalid
  double heading_sigma_limit_deg = 2.5;  // MEKF: heading invalid while its 1-sigma exceeds this
  double tilt_sigma_limit_deg = 1.5;     // MEKF: attitude invalid while its 1-sigma tilt exceeds this
  double accel_tolerance_g = 0.1;  // accelerometer weight falls to 0 at | |a|lp - 1 g | = this
  double turn_rate_tolerance_deg_s = 1.0;  // no airspeed: weight falls to 0 at this turn rate
  double max_gap_s = 0.1;          // a gap in the gyro data longer than this: realign
  double gyro_noise_dps_rt_Hz = 0.015;     // gyro rate noise density (the filter's process noise)
  double gyro_bias_drift_dps_per_rt_s = 0.002;  // gyro bias random walk (the filter's bias noise)
  double gyro_bias_initial_dps = 2.0;      // turn-on bias uncertainty (1 sigma)
  bool operator==(const AhrsConfig&) const = default;
};

// The built-in simulator's settings (platform/sim, the [sim] section). The simulator is a sensor
// port, not a component: only SimSensorPort (which copies this section) and the command line
// read it; no component and not the topology is given it.
struct SimConfig {
  double field_total_G = 0.5;      // Earth field strength
  double dip_deg = 60.0;           // inclination, down positive
  double declination_deg = 0.0;    // rotates the field's horizontal part east of true north
  std::uint32_t seed = 1;          // pseudo-random seed: same seed, same flight
  double mag_noise_G = 85e-6;      // Table 1: noise, 10 Hz bandwidth
  double mag_linearity_fs = 0.0005;    // Table 1: 0.05 %FS
  double mag_hysteresis_fs = 0.0008;   // Table 1: 0.08 %FS
  double mag_repeatability_fs = 0.0008;  // Table 1: 0.08 %FS
  double mag_full_scale_G = 0.4;   // Table 1's FS
  double bridge_offset_mV = -0.3;  // bridge offset (the note's Figure 6 part shows -3 mV; a
                                   // 12-bit +/-800 mG design trims it to this order)
  double bridge_offset_tempco_mV_per_C = 0.002;
  double amp_offset_mV = 0.05;     // amplifier input offset (referred to its input)
  double sensitivity_tempco_per_C = -0.003;   // matched on all axes; cancels in the ratio
  double sensitivity_mismatch_per_C = 0.0001;  // the note's residual 0.01 %/degC
  double acc_noise_g = 0.0005;
  double acc_offset_g = 0.0;
  double temp_start_C = 20.0;
  double temp_rate_C_per_s = 0.0;
  std::vector<double> hard_iron_G = {0.0, 0.0, 0.0};
  std::vector<double> soft_iron = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major 3x3
  // Rate gyro (used when gyro.present): MEMS-class errors.
  std::vector<double> gyro_bias_dps = {0.2, -0.15, 0.1};  // turn-on bias, body FRD, deg/s
  double gyro_bias_tempco_dps_per_C = 0.005;  // bias drift with temperature (signs +, -, + by axis)
  double gyro_scale_error = 0.003;            // scale-factor error (signs +, -, + by axis)
  double gyro_misalignment_deg = 0.1;         // non-orthogonality of the gyro axes
  double gyro_noise_dps_rt_Hz = 0.01;         // rate noise density (rms = density * sqrt(rate/2))
  // Engine vibration felt by the sensors: at `vibration_rpm` a propeller of `vibration_blades`
  // blades puts lines at rpm / 60 (shaft, 0.6 of the peak) and blades * rpm / 60 Hz (blade pass,
  // 0.4): 40 and 80 Hz for two blades at 2400 rpm; sampled as it comes (at 100 Hz, 80 Hz aliases
  // to 20 Hz). The peak is on body z, half of it on x and y. 0 = none.
  double vibration_g = 0.0;        // peak in the specific force (body z), g
  double vibration_dps = 0.0;      // peak in the angular rate (body z), deg/s
  double vibration_rpm = 2400.0;
  int vibration_blades = 2;
  bool operator==(const SimConfig&) const = default;
};

enum class PositionSource { kNone, kConfig };

struct PositionConfig {            // where the node is when no GPS on the bus says otherwise
  PositionSource source = PositionSource::kNone;  // none: no true heading, no field checks
  double lat_deg = 0.0;            // WGS84 geodetic latitude, north +
  double lon_deg = 0.0;            // east +
  double alt_m = 0.0;              // height above the WGS84 ellipsoid
  double decimal_year = 0.0;       // 0: the system clock's date at start-up (set by the platform)
  bool operator==(const PositionConfig&) const = default;
};

struct GeomagneticConfig {         // the geomagnetic model and the checks against it
  std::string model_name = "wmm2025";  // NAME.wmm + NAME.wmm.cof (GeographicLib format)
  std::string model_path;          // folder; empty: the build's/installed model, then
                                   // GEOGRAPHICLIB_MAGNETIC_PATH, then the system folder
  double recompute_distance_m = 1000.0;  // evaluate again after moving this far
  double recompute_period_s = 60.0;      // and at least this often
  double field_strength_tolerance_pct = 8.0;  // | |field| - F | / F above this: disturbance
  double dip_tolerance_deg = 3.0;  // |measured dip - I| above this: disturbance
  double blackout_H_nT = 2000.0;   // horizontal intensity below this: heading invalid
  double caution_H_nT = 6000.0;    // below this (and above blackout): caution
  bool operator==(const GeomagneticConfig&) const = default;
};

struct CalibrationConfig {         // the calibration store and the calibrator
  std::string sensor_id = "strapdown-0001";  // identity of this sensor head; a stored calibration
                                             // made for another identity is rejected (<= 31 chars)
  bool operator==(const CalibrationConfig&) const = default;
};

struct PathsConfig {
  std::string calibration_file = "strapdown-cal.bin";
  std::string can_log_file = "strapdown-can.log";
  bool operator==(const PathsConfig&) const = default;
};

struct CanConfig {                 // the CAN bus (strapdown run --can IFACE | --can-log FILE)
  int node_id = 1;                 // node ID in byte 0 of every frame (1-255), overridden by --node-id
  std::string profile = "canaerospace";  // "canaerospace" (V1.7, default) or "canfix" (MakerPlane)
  // The bus's bit rate (the interface's, set with ip link: the node cannot read it from vcan or a
  // log) and the share of it this node's periodic frames may take: above it (worst-case bit
  // stuffing, default intervals) `run` warns at start-up and runs anyway.
  int bitrate_bps = 250000;        // 10 000 - 1 000 000 (classic CAN); CAN-FIX's 250 kbit/s
  double max_bus_share_pct = 25.0;  // percent of bitrate_bps, 0.1-100
  bool operator==(const CanConfig&) const = default;
};

struct RealtimeConfig {            // real-time scheduling of `strapdown run` (docs/service.md)
  int fifo_priority = 0;           // SCHED_FIFO priority 1-99; 0 = the default scheduler
  std::vector<int> cpu_affinity;   // CPUs to run on; empty = any
  bool lock_memory = false;        // mlockall(MCL_CURRENT | MCL_FUTURE) before the loop
  int prefault_stack_kB = 0;       // stack touched before the loop, kB (0-4096)
  bool operator==(const RealtimeConfig&) const = default;
};

struct SensorsConfig {              // where `run` and `record` read their sensors (--sensors overrides)
  // "sim:PROFILE", "replay:FILE", "iio:MAG,ACC[,GYRO]" or "bridge:ADC[,STRAP][;iio:ACC[,GYRO]]"
  // (docs/hardware.md)
  std::string source = "sim:turn";
  bool operator==(const SensorsConfig&) const = default;
};

struct IioConfig {                 // Linux IIO sensors (--sensors iio:...; docs/hardware.md)
  std::string sysfs_root = "/sys";  // devices are looked up under SYSFS_ROOT/bus/iio/devices
  // Board rotation per sensor, row-major 3x3, applied after the driver's mount matrix in the IIO
  // reference frame (X right, Y forward, Z up); must be a rotation (orthonormal, det +1).
  std::vector<double> mag_rotation = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::vector<double> acc_rotation = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::vector<double> gyro_rotation = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double reopen_period_s = 1.0;    // a lost device is looked for again this often
  // The triggered buffer (/dev/iio:deviceN) instead of sysfs polling, per sensor: the name of the
  // IIO trigger that drives the device's scans ("" = sysfs polling). On real hardware a chip with
  // an interrupt line has its own data-ready trigger ("mpu6050-dev1"), hence one key per sensor
  // (a driver without one, hmc5843, needs a software trigger); one device as ACC and GYRO takes
  // the same trigger for both.
  std::string mag_buffer_trigger;
  std::string acc_buffer_trigger;
  std::string gyro_buffer_trigger;
  std::string dev_root = "/dev";   // the buffers' character devices are DEV_ROOT/iio:deviceN
  // A frame that finds no new scan reuses the newest one while it was read at most this long ago
  // (the trigger and the frame are not in step: at equal rates some frames find two scans, some
  // none); older, or 0, is no data (NaN, flagged). Silent for iio.reopen_period_s: the device is lost.
  double buffer_max_age_s = 0.05;
  bool operator==(const IioConfig&) const = default;
};

// The application note's own circuit (--sensors bridge:...; docs/hardware.md): three MR bridges
// through their amplifiers into an IIO ADC's voltage channels, the set/reset strap driver pulsed
// from a GPIO line, the tilt sensor from IIO.
struct BridgeConfig {
  std::string adc = "ads1015";     // IIO selector of the ADC (bridge:ADC overrides)
  // The ADC channel of each body axis (FRD: x forward, y right, z down), as IIO names it:
  // "voltage0" (single-ended) or "voltage0-voltage1" (differential).
  std::string x_channel = "voltage0";
  std::string y_channel = "voltage1";
  std::string z_channel = "voltage2";
  // Volts at the ADC input per gauss along each body axis (bridge sensitivity x bridge supply x
  // amplifier gain; 1 mV/V/G x 5 V x 128 = 0.64 V/G); a negative value flips a bridge wired the
  // other way round.
  std::vector<double> sensitivity_V_per_G = {0.64, 0.64, 0.64};
  // The ADC voltage at zero field (the amplifier's reference), per axis: set/reset cancels what
  // is left of the bridge's own offset, this only keeps the counts bipolar and off the rails.
  std::vector<double> offset_V = {1.024, 1.024, 1.024};
  std::string acc;                 // IIO selector of the accelerometer (";iio:ACC" overrides); required
  std::string gyro;                // IIO selector of a rate gyro; "" = none
  std::string strap_chip = "gpiochip0";  // libgpiod's lookup: a name, a number, a label or a /dev path
  int strap_set_line = 0;          // the strap driver's line (offset on the chip)
  int strap_reset_line = -1;       // -1: one line, its edges are the pulses; else a separate RESET line
  // One line: the level that makes a SET pulse (its edge into it) and the level that makes a
  // RESET pulse; they must differ. Two lines: each line's active level (driven there, then back).
  int strap_set_level = 1;
  int strap_reset_level = 0;
  bool operator==(const BridgeConfig&) const = default;
};

// The whole file as parsed, held by the command line (and tests). The node is built from its
// sections: each component is constructed from its own and copies it; the topology, the
// sensor ports and the simulator keep only the sections they read, never a whole NodeConfig.
struct NodeConfig {
  FrameConfig frame;
  BudgetConfig budget;
  MagConfig mag;
  AccConfig acc;
  TempConfig temp;
  GyroConfig gyro;
  SetResetConfig set_reset;
  AttitudeConfig attitude;
  MonitorConfig monitor;
  AhrsConfig ahrs;
  SimConfig sim;
  PathsConfig paths;
  CalibrationConfig calibration;
  PositionConfig position;
  GeomagneticConfig geomagnetic;
  CanConfig can;
  RealtimeConfig realtime;
  SensorsConfig sensors;
  IioConfig iio;
  BridgeConfig bridge;
  bool operator==(const NodeConfig&) const = default;
};

struct ConfigResult {
  std::optional<NodeConfig> config;
  std::vector<std::string> errors;  // each names the offending key
};

// Parses TOML text over the defaults. An unknown key, a wrong type or an out-of-range value is an
// error naming the key; nothing is silently defaulted.
ConfigResult parse_config(const std::string& toml_text, const std::string& source_name);
// The shipped file is 13 kB; anything past this limit is not a config (/dev/zero, a log given by
// mistake) and is refused after reading at most this much. A folder is refused by name.
inline constexpr std::size_t kMaxConfigBytes = 1 << 20;
ConfigResult load_config_file(const std::string& path);
// All the [budget] keys together: what one minor frame must hold when every task runs in it.
double budget_total_us(const BudgetConfig& budget);

// The rules a configuration must meet at a given sample rate (every window, filter and hold is
// in seconds, but a window must still hold enough samples): each error names the key. Checked
// for frame.rate_Hz by parse_config, and by replay for the rate its input's time stamps show.
std::vector<std::string> rate_errors(const NodeConfig& config, double rate_Hz);
// The sample rate of a recording from its time stamps: the median interval, so jitter and the
// odd gap do not move it. 0 when fewer than two samples.
double rate_from_time_stamps_Hz(const std::vector<std::int64_t>& time_ns);

// Empty when `m` (row-major 3x3) is a rotation: orthonormal to 1e-6 and determinant +1;
// otherwise what is wrong with it (a reflection, a scaled or sheared matrix).
std::string rotation_problem(const std::vector<double>& m);

// Derived constants used by more than one component.
double mag_volts_per_count(const MagConfig& mag);
double mag_volts_per_gauss(const MagConfig& mag);
double mag_counts_per_gauss(const MagConfig& mag);
double acc_g_per_count(const AccConfig& acc);
double gyro_dps_per_count(const GyroConfig& gyro);

}  // namespace strapdown
