// The application note's own circuit as a SensorPort: three MR bridges, each through its
// amplifier into a voltage channel of an IIO ADC (ti-ads1015: `ads1015`), the set/reset strap
// driver pulsed through a StrapPort (a GPIO line: platform/linux/gpio_strap), the accelerometer
// (and a gyro) from IIO as for iio:. The set/reset sequencer drives it exactly as it drives the
// simulator: strap pulse, conversion, strap pulse, conversion. Design note: README.md here; the
// user's side: docs/hardware.md.
//
// Counts: the sequencer and sensor_acquisition work in the counts of [mag] (adc_bits, and the
// counts per gauss its bridge, supply and gain give). This port turns the ADC's volts into those
// counts with the real circuit's per-axis sensitivity and zero-field voltage of [bridge]:
//   counts = round((V - offset_V) / sensitivity_V_per_G x counts_per_G([mag])), held to the rails
// so sensor_acquisition's saturation check sees a bridge beyond full scale. The accelerometer's g
// and the gyro's deg/s become [acc] / [gyro] counts the same way.
//
// open() allocates; read_adc() is one pread per bridge channel on kept-open files plus the IIO
// port's reads, and allocates nothing, nor does losing the ADC and reopening it.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "interfaces/clock_port.hpp"
#include "interfaces/sensor_port.hpp"
#include "interfaces/strap_port.hpp"
#include "libraries/node_config/node_config.hpp"
#include "platform/linux/gpio_strap/gpio_strap.hpp"
#include "platform/linux/iio_sensor_port/iio_sensor_port.hpp"

namespace strapdown {

// "ADC[,STRAP][;iio:ACC[,GYRO]]" (after "bridge:"); what is left out comes from [bridge].
struct BridgeSensorsSpec {
  std::string adc;        // IIO selector
  GpioStrapSpec strap;    // chip, line(s), levels
  IioSensorsSpec tilt;    // mag empty: the field is the bridges'
};
std::optional<BridgeSensorsSpec> parse_bridge_sensors(const std::string& text, const BridgeConfig& config,
                                                      std::string& error);

class BridgeSensorPort final : public SensorPort {
 public:
  struct Counters {
    std::uint32_t conversions = 0;      // read_adc() calls that returned a conversion
    std::uint32_t adc_read_errors = 0;  // conversions without data from the ADC (lost or failing)
    std::uint32_t tilt_read_errors = 0; // conversions without data from the accelerometer or gyro
    std::uint32_t adc_lost = 0;         // a working ADC began to fail
    std::uint32_t adc_reopen_attempts = 0;
    std::uint32_t adc_reopened = 0;
    std::uint32_t adc_renumbered = 0;   // ... of those, under another iio:deviceN than before
    std::uint32_t clamped = 0;          // conversions with a bridge beyond the [mag] counts' range
    int last_errno = 0;
  };

  // config: [bridge] (channels, sensitivities, offsets), [mag]/[acc]/[gyro]/[temp] for the counts,
  // [iio] for the tilt sensor. clock: the reopen schedule (and the tilt sensor's time stamps).
  BridgeSensorPort(const NodeConfig& config, ClockPort& clock, StrapPort& strap);
  ~BridgeSensorPort() override;
  BridgeSensorPort(const BridgeSensorPort&) = delete;
  BridgeSensorPort& operator=(const BridgeSensorPort&) = delete;

  // Finds the ADC and its three channels, opens them, opens the tilt sensor through the IIO port
  // (its plausibility check included) and reads one conversion. False with error(): exit 2.
  bool open(const std::string& adc_selector, const IioSensorsSpec& tilt);

  bool pulse_strap(StrapPulse pulse) override { return strap_.pulse(pulse); }
  bool read_adc(AdcFrame& out) override;

  const std::string& error() const { return error_; }
  const Counters& counters() const { return counters_; }
  const IioSensorPort::Counters& tilt_counters() const { return tilt_.counters(); }
  bool has_gyro() const { return tilt_.has_gyro(); }
  // The last conversion's voltages at the ADC, body x, y, z (V).
  const Eigen::Vector3d& last_volts() const { return last_volts_; }
  // "iio:device4": where the ADC was last opened (it may have moved since start-up).
  const char* adc_device() const { return adc_current_id_.data(); }
  std::vector<std::string> describe() const;

 private:
  struct Channel {
    std::string name;         // "voltage0"
    std::string raw_file, scale_file, offset_file;  // offset_file "" = none
    double scale_mV = 1.0;    // the ABI's unit for voltage: millivolts per LSB
    double offset_lsb = 0.0;
    int fd = -1;
  };
  // The channels' files, by name, in the ADC's device folder `folder_fd`.
  bool open_adc(int folder_fd, bool report);
  bool reopen_adc();
  void close_adc();

  // The sections it reads after construction, copied; not the whole NodeConfig.
  AttitudeConfig attitude_;
  TempConfig temp_;
  IioConfig iio_;
  BridgeConfig bridge_;
  ClockPort& clock_;
  StrapPort& strap_;
  IioSensorPort tilt_;
  std::string adc_id_, adc_name_;  // as found at start-up (the messages)
  IioDeviceLocator adc_locator_;     // the ADC looked for again by the user's selector
  std::array<char, IioDeviceLocator::kIdCapacity> adc_current_id_{};
  std::array<Channel, 3> channels_;
  bool adc_ok_ = false;
  TimeNs next_reopen_ns_ = 0;
  TimeNs reopen_period_ns_;
  std::array<double, 3> counts_per_V_{};
  std::array<double, 3> offset_V_{};
  std::int32_t mag_max_count_, mag_min_count_;
  double acc_counts_per_g_, gyro_counts_per_dps_;
  std::int32_t acc_max_count_, gyro_max_count_;
  std::int32_t temp_counts_;
  Eigen::Vector3d last_volts_ = Eigen::Vector3d::Zero();
  bool starting_ = false;
  std::string error_;
  Counters counters_{};
};

}  // namespace strapdown
