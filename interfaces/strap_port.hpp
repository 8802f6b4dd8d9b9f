// Strap port: the set/reset strap driver alone, for a sensor port that builds the note's circuit
// from parts (an ADC here, a GPIO line there). Behind an interface so the bridge's tests can
// count pulses without a GPIO chip.
#pragma once

#include "interfaces/sensor_port.hpp"

namespace strapdown {

class StrapPort {
 public:
  virtual ~StrapPort() = default;
  // Fires a set or reset current pulse. False: the line could not be driven (a strap fault).
  virtual bool pulse(StrapPulse pulse) = 0;
};

}  // namespace strapdown
