// Airspeed port: the true airspeed the AHRS removes the centripetal acceleration (w x v) with.
// Implemented by CANaerospace frames from the bus (components/can_airspeed_input) and by tests;
// without one (or while it has nothing fresh) the AHRS uses ahrs.airspeed_kt, and without that
// it weighs gravity down in turns instead (components/ahrs/README.md).
#pragma once

namespace strapdown {

class AirspeedPort {
 public:
  virtual ~AirspeedPort() = default;
  // The newest true airspeed in m/s while it is fresh; false (out untouched) when there is none.
  // Called once per sample, so an implementation must not allocate.
  virtual bool latest_m_s(double& out) = 0;
};

}  // namespace strapdown
