#include "platform/linux/cli/real_sensors.hpp"

#include <cstdio>
#include <string>

namespace strapdown::cli {

bool open_iio_sensors(IioSensorPort& port, const IioSensorsSpec& spec, const char* command) {
  if (!port.open(spec)) {
    std::fprintf(stderr, "strapdown %s: %s\n", command, port.error().c_str());
    return false;
  }
  for (const std::string& line : port.describe()) std::fprintf(stderr, "strapdown %s: %s\n", command, line.c_str());
  return true;
}

bool open_bridge_sensors(BridgeSensorPort& port, GpioStrap& strap, const BridgeSensorsSpec& spec, const char* command) {
  if (!port.open(spec.adc, spec.tilt)) {
    std::fprintf(stderr, "strapdown %s: %s\n", command, port.error().c_str());
    return false;
  }
  // The strap is requested once the ADC is known to be there: the port only pulses it later.
  if (!strap.open(spec.strap)) {
    std::fprintf(stderr, "strapdown %s: %s\n", command, strap.error().c_str());
    return false;
  }
  std::fprintf(stderr, "strapdown %s: %s\n", command, strap.describe().c_str());
  for (const std::string& line : port.describe()) std::fprintf(stderr, "strapdown %s: %s\n", command, line.c_str());
  return true;
}

}  // namespace strapdown::cli
