// Real sensors for `run` and `record` (docs/hardware.md): opening them and saying what was found
// is the same for both commands, so it is written once. Every line goes to standard error,
// prefixed "strapdown COMMAND: "; false when a part is missing (the reason printed).
#pragma once

#include "platform/linux/bridge_sensor_port/bridge_sensor_port.hpp"
#include "platform/linux/gpio_strap/gpio_strap.hpp"
#include "platform/linux/iio_sensor_port/iio_sensor_port.hpp"

namespace strapdown::cli {

// The IIO devices of `spec`, and one line each of what they are.
bool open_iio_sensors(IioSensorPort& port, const IioSensorsSpec& spec, const char* command);
// The note's circuit: the bridges' ADC and the tilt sensor first, then the strap's GPIO line(s).
bool open_bridge_sensors(BridgeSensorPort& port, GpioStrap& strap, const BridgeSensorsSpec& spec, const char* command);

}  // namespace strapdown::cli
