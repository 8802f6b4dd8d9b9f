// Sensor port: what the node's electronics offer the software. A three-axis MR bridge behind an
// amplifier and an ADC, a set/reset strap driver, a tilt sensor (3-axis accelerometer, or a
// 2-axis tilt sensor on the first two accelerometer channels), a temperature sensor and, where
// fitted, a three-axis rate gyro (config gyro.present).
// Counts are signed, two's-complement, bipolar around zero volts at the ADC input.
#pragma once

#include <array>
#include <cstdint>

namespace strapdown {

enum class StrapPulse : std::uint8_t { kSet, kReset };

struct AdcFrame {
  std::array<std::int32_t, 3> mag_counts{};  // MR bridge x, y, z after the amplifier (body FRD)
  std::array<std::int32_t, 3> acc_counts{};  // accelerometer x, y, z specific force (body FRD)
  std::int32_t temp_counts = 0;              // temperature sensor
  std::array<std::int32_t, 3> gyro_counts{}; // rate gyro p, q, r (body FRD, right-handed); 0 when none
};

class SensorPort {
 public:
  virtual ~SensorPort() = default;
  // Fires a set or reset current pulse through the strap. False: the driver reported a fault.
  virtual bool pulse_strap(StrapPulse pulse) = 0;
  // Converts every channel once. False: the conversion failed (timeout, bus error).
  virtual bool read_adc(AdcFrame& out) = 0;
};

}  // namespace strapdown
