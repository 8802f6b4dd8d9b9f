#include "platform/linux/bridge_sensor_port/bridge_sensor_port.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

namespace strapdown {
namespace {

constexpr const char* kAxisNames[3] = {"x", "y", "z"};

bool exists(const std::string& path) {
  struct stat st{};
  return ::stat(path.c_str(), &st) == 0;
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  if (!text.empty() && text.back() == separator) parts.push_back("");
  if (text.empty()) parts.push_back("");
  return parts;
}

std::int32_t clamp_count(double counts, std::int32_t min_count, std::int32_t max_count, bool& clamped) {
  if (counts > max_count) {
    clamped = true;
    return max_count;
  }
  if (counts < min_count) {
    clamped = true;
    return min_count;
  }
  return static_cast<std::int32_t>(std::lround(counts));
}

}  // namespace

std::optional<BridgeSensorsSpec> parse_bridge_sensors(const std::string& text, const BridgeConfig& config,
                                                      std::string& error) {
  const std::string usage = "--sensors bridge: takes ADC[,STRAP][;iio:ACC[,GYRO]] (STRAP = CHIP:LINE or "
                            "CHIP:SET_LINE/RESET_LINE; what is left out comes from [bridge]), not 'bridge:" + text + "'";
  BridgeSensorsSpec spec;
  spec.strap.chip = config.strap_chip;
  spec.strap.set_line = config.strap_set_line;
  spec.strap.reset_line = config.strap_reset_line;
  spec.strap.set_level = config.strap_set_level;
  spec.strap.reset_level = config.strap_reset_level;
  const std::size_t semicolon = text.find(';');
  const std::vector<std::string> circuit = split(text.substr(0, semicolon), ',');
  if (circuit.size() > 2) {
    error = usage;
    return std::nullopt;
  }
  spec.adc = circuit[0].empty() ? config.adc : circuit[0];
  if (spec.adc.empty()) {
    error = usage + ": no ADC (bridge:ADC or bridge.adc)";
    return std::nullopt;
  }
  if (circuit.size() == 2 && !parse_strap_text(circuit[1], spec.strap, error)) {
    error = "--sensors bridge:" + text + ": " + error;
    return std::nullopt;
  }
  spec.tilt.acc = config.acc;
  spec.tilt.gyro = config.gyro;
  if (semicolon != std::string::npos) {
    const std::string tilt = text.substr(semicolon + 1);
    const std::vector<std::string> parts = tilt.rfind("iio:", 0) == 0 ? split(tilt.substr(4), ',') : std::vector<std::string>{};
    if (parts.empty() || parts.size() > 2 ||
        std::any_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty(); })) {
      error = usage + ": after ';' comes iio:ACC or iio:ACC,GYRO";
      return std::nullopt;
    }
    spec.tilt.acc = parts[0];
    spec.tilt.gyro = parts.size() == 2 ? parts[1] : "";
  }
  if (spec.tilt.acc.empty()) {
    error = "--sensors bridge:" + text + ": no accelerometer (the tilt sensor): add ;iio:ACC or set bridge.acc";
    return std::nullopt;
  }
  return spec;
}

BridgeSensorPort::BridgeSensorPort(const NodeConfig& config, ClockPort& clock, StrapPort& strap)
    : attitude_(config.attitude),
      temp_(config.temp),
      iio_(config.iio),
      bridge_(config.bridge),
      clock_(clock),
      strap_(strap),
      tilt_(config, clock),
      reopen_period_ns_(from_seconds(config.iio.reopen_period_s)),
      mag_max_count_(static_cast<std::int32_t>((1LL << (config.mag.adc_bits - 1)) - 1)),
      mag_min_count_(static_cast<std::int32_t>(-(1LL << (config.mag.adc_bits - 1)))),
      acc_counts_per_g_(1.0 / acc_g_per_count(config.acc)),
      gyro_counts_per_dps_(1.0 / gyro_dps_per_count(config.gyro)),
      acc_max_count_(static_cast<std::int32_t>((1LL << (config.acc.adc_bits - 1)) - 1)),
      gyro_max_count_(static_cast<std::int32_t>((1LL << (config.gyro.adc_bits - 1)) - 1)),
      // IIO gives no temperature here: the counts of [mag].reference_temp_C, where the MR
      // sensitivity tempco correction is neutral.
      temp_counts_(static_cast<std::int32_t>(
          std::lround((config.mag.reference_temp_C - config.temp.offset_C) / config.temp.C_per_count))) {
  const double counts_per_G = mag_counts_per_gauss(config.mag);
  for (int axis = 0; axis < 3; ++axis) {
    counts_per_V_[axis] = counts_per_G / config.bridge.sensitivity_V_per_G[axis];
    offset_V_[axis] = config.bridge.offset_V[axis];
  }
}

BridgeSensorPort::~BridgeSensorPort() { close_adc(); }

bool BridgeSensorPort::open(const std::string& adc_selector, const IioSensorsSpec& tilt) {
  if (attitude_.tilt_sensor != TiltSensorKind::kAccelerometer) {
    error_ = "bridge: the tilt sensor comes from an IIO accelerometer: attitude.tilt_sensor must be \"accelerometer\"";
    return false;
  }
  if (temp_.stuck_count > 0) {
    // The samples carry a constant temperature (no channel for it yet): a stuck check on it
    // would flag every sample after stuck_count frames.
    error_ = "bridge: there is no temperature channel (the samples carry mag.reference_temp_C), so key "
             "'temp.stuck_count' must be 0";
    return false;
  }
  std::string list_error;
  const std::vector<IioDeviceInfo> devices = list_iio_devices(iio_.sysfs_root, list_error);
  if (!list_error.empty()) {
    error_ = "ADC: " + list_error;
    return false;
  }
  std::string find_error;
  const std::optional<IioDeviceInfo> device = find_iio_device(devices, adc_selector, find_error);
  if (!device) {
    error_ = "ADC: " + find_error;
    return false;
  }
  adc_id_ = device->id;
  adc_name_ = device->name;
  const std::string names[3] = {bridge_.x_channel, bridge_.y_channel, bridge_.z_channel};
  for (int axis = 0; axis < 3; ++axis) {
    Channel& c = channels_[axis];
    c.name = names[axis];
    const std::string base = device->path + "/in_" + c.name;
    c.raw_file = base + "_raw";
    if (!exists(c.raw_file)) {
      error_ = "ADC " + adc_id_ + " (" + adc_name_ + ") has no channel " + c.name + " (no " + c.raw_file +
               ") for body " + kAxisNames[axis] + " (key 'bridge." + kAxisNames[axis] +
               "_channel'); `strapdown iio list` shows what it offers";
      return false;
    }
    // Per channel, or the one the type shares; the ABI's voltage unit is the millivolt.
    c.scale_file = exists(base + "_scale") ? base + "_scale" : device->path + "/in_voltage_scale";
    if (!exists(c.scale_file)) {
      error_ = "ADC " + adc_id_ + " (" + adc_name_ + "): no " + base + "_scale nor in_voltage_scale: the node "
               "cannot turn channel " + c.name + " into volts";
      return false;
    }
    c.offset_file = exists(base + "_offset")                        ? base + "_offset"
                    : exists(device->path + "/in_voltage_offset") ? device->path + "/in_voltage_offset"
                                                                  : "";
  }
  adc_locator_.prepare(iio_.sysfs_root, adc_selector, *device);
  std::snprintf(adc_current_id_.data(), adc_current_id_.size(), "%s", device->id.c_str());
  const int folder_fd = ::open(device->path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (folder_fd < 0) {
    error_ = "ADC " + adc_id_ + " (" + adc_name_ + "): " + iio_read_error_text(device->path, errno);
    return false;
  }
  const bool opened = open_adc(folder_fd, true);
  ::close(folder_fd);
  if (!opened) {
    error_ = "ADC " + adc_id_ + " (" + adc_name_ + "): " + error_;
    return false;
  }
  if (!tilt_.open(tilt)) {
    error_ = tilt_.error();
    return false;
  }
  AdcFrame first;
  starting_ = true;
  const bool ok = read_adc(first);
  starting_ = false;
  if (!ok) {
    error_ = "ADC " + adc_id_ + " (" + adc_name_ + "): the first conversion failed: " + error_;
    return false;
  }
  counters_ = Counters{};
  return true;
}

bool BridgeSensorPort::reopen_adc() {
  std::array<char, IioDeviceLocator::kIdCapacity> id{};
  const int folder_fd = adc_locator_.open_matching(id);
  if (folder_fd < 0) return false;
  const bool opened = open_adc(folder_fd, false);
  ::close(folder_fd);
  if (!opened) return false;
  if (std::strcmp(id.data(), adc_current_id_.data()) != 0) ++counters_.adc_renumbered;
  adc_current_id_ = id;
  return true;
}

bool BridgeSensorPort::open_adc(int folder_fd, bool report) {
  for (Channel& c : channels_) {
    c.fd = ::openat(folder_fd, iio_file_name(c.raw_file), O_RDONLY | O_CLOEXEC);
    if (c.fd < 0) {
      if (report) error_ = iio_read_error_text(c.raw_file, errno);
      close_adc();
      return false;
    }
    // Scale and offset again on every open: a driver that came back is at its default range.
    if (const int e = iio_read_number_at(folder_fd, c.scale_file, c.scale_mV); e != 0) {
      if (report) error_ = iio_read_error_text(c.scale_file, e);
      close_adc();
      return false;
    }
    c.offset_lsb = 0.0;
    if (!c.offset_file.empty()) {
      if (const int e = iio_read_number_at(folder_fd, c.offset_file, c.offset_lsb); e != 0) {
        if (report) error_ = iio_read_error_text(c.offset_file, e);
        close_adc();
        return false;
      }
    }
  }
  adc_ok_ = true;
  return true;
}

void BridgeSensorPort::close_adc() {
  for (Channel& c : channels_) {
    if (c.fd >= 0) ::close(c.fd);
    c.fd = -1;
  }
  adc_ok_ = false;
}

// A failed conversion is the sequencer's ADC fault (that frame's measurement flagged adc_fault,
// the heading invalid): the bridge channels failing, or the tilt sensor, whose g are part of the
// same conversion in the sensor port's contract.
bool BridgeSensorPort::read_adc(AdcFrame& out) {
  const TimeNs now_ns = clock_.now_ns();
  if (!adc_ok_) {
    if (now_ns < next_reopen_ns_) {
      ++counters_.adc_read_errors;
      return false;
    }
    // Looked for again by the user's selector (it may be back under another number); the
    // listing, open() and pread() allocate nothing.
    ++counters_.adc_reopen_attempts;
    next_reopen_ns_ = now_ns + reopen_period_ns_;
    if (!reopen_adc()) {
      ++counters_.adc_read_errors;
      return false;
    }
    ++counters_.adc_reopened;
  }
  Eigen::Vector3d volts;
  for (int axis = 0; axis < 3; ++axis) {
    Channel& c = channels_[axis];
    char buffer[32];
    const ssize_t n = ::pread(c.fd, buffer, sizeof buffer - 1, 0);
    long long raw = 0;
    bool good = n > 0;
    if (good) {
      buffer[n] = '\0';
      good = iio_parse_integer(buffer, raw);
      if (!good) counters_.last_errno = EINVAL;
    } else {
      // EIO / ETIMEDOUT from the bus, ENODEV after an unbind; 0 bytes: the file was emptied.
      counters_.last_errno = n < 0 ? errno : ENODATA;
    }
    if (!good) {
      // Words only at start-up: in the loop a message would allocate.
      if (starting_) error_ = iio_read_error_text(c.raw_file, counters_.last_errno);
      ++counters_.adc_read_errors;
      ++counters_.adc_lost;
      close_adc();
      next_reopen_ns_ = now_ns + reopen_period_ns_;
      return false;
    }
    volts[axis] = (static_cast<double>(raw) + c.offset_lsb) * c.scale_mV * 1e-3;
  }
  last_volts_ = volts;
  SensorSample tilt;
  tilt_.read(tilt);
  if (!tilt.acc_g.allFinite() || (tilt.gyro_present && !tilt.gyro_dps.allFinite())) {
    if (starting_) error_ = "the accelerometer or gyro read failed: " + tilt_.error();
    ++counters_.tilt_read_errors;
    return false;
  }
  bool clamped = false;
  for (int axis = 0; axis < 3; ++axis) {
    out.mag_counts[axis] =
        clamp_count((volts[axis] - offset_V_[axis]) * counts_per_V_[axis], mag_min_count_, mag_max_count_, clamped);
    bool ignored = false;  // sensor_acquisition judges the tilt sensor's range in g itself
    out.acc_counts[axis] =
        clamp_count(tilt.acc_g[axis] * acc_counts_per_g_, -acc_max_count_ - 1, acc_max_count_, ignored);
    out.gyro_counts[axis] = tilt.gyro_present ? clamp_count(tilt.gyro_dps[axis] * gyro_counts_per_dps_,
                                                            -gyro_max_count_ - 1, gyro_max_count_, ignored)
                                              : 0;
  }
  out.temp_counts = temp_counts_;
  if (clamped) ++counters_.clamped;
  ++counters_.conversions;
  return true;
}

std::vector<std::string> BridgeSensorPort::describe() const {
  std::vector<std::string> lines;
  for (int axis = 0; axis < 3; ++axis) {
    const Channel& c = channels_[axis];
    std::ostringstream line;
    line << "bridge " << kAxisNames[axis] << ": ADC " << adc_id_ << " (" << adc_name_ << ") in_" << c.name
         << "_raw x " << c.scale_mV << " mV, zero field at " << offset_V_[axis] << " V, "
         << bridge_.sensitivity_V_per_G[axis] << " V/G";
    lines.push_back(line.str());
  }
  for (const std::string& l : tilt_.describe()) lines.push_back(l);
  return lines;
}

}  // namespace strapdown
