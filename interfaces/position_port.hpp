// Position port: where the node is and what date it is, for the geomagnetic model.
// Implemented by the configuration (FixedPositionPort below: the [position] section) and by GPS
// frames from the bus (components/can_position_input, CANaerospace). The port only reports; the
// geomagnetic monitor decides when a move is large enough to evaluate the model again.
#pragma once

namespace strapdown {

struct PositionFix {
  double lat_deg = 0.0;       // WGS84 geodetic latitude, north +
  double lon_deg = 0.0;       // east +
  double alt_m = 0.0;         // height above the WGS84 ellipsoid (the geoid's +/-100 m is
                              // immaterial to the field)
  double decimal_year = 0.0;  // e.g. 2027.5 = 1 July 2027
  bool valid = false;
};

class PositionPort {
 public:
  virtual ~PositionPort() = default;
  // The newest fix; false (and out untouched) when there is none. Called once per frame, so an
  // implementation must not allocate.
  virtual bool latest(PositionFix& out) = 0;
};

// A position that never moves: the configured one (an installation on the ground, a replay of a
// recording made at a known place), or none at all.
class FixedPositionPort final : public PositionPort {
 public:
  FixedPositionPort() = default;
  explicit FixedPositionPort(const PositionFix& fix) : fix_(fix) {}
  bool latest(PositionFix& out) override {
    if (!fix_.valid) return false;
    out = fix_;
    return true;
  }

 private:
  PositionFix fix_{};
};

}  // namespace strapdown
