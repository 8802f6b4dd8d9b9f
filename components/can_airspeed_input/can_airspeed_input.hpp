// can_airspeed_input: the airspeed port fed by CANaerospace true-airspeed frames from the bus
// (dbc/strapdown-canaerospace.dbc's TrueAirspeed, ID 316: FLOAT m/s, the spec's type; the spec's
// air data computer sends it every 100 ms).
//
// A DLC other than 8, a data type other than FLOAT, a non-zero service code (the sender says the
// data is not good), a non-finite or out-of-range value (below 0 or above 350 m/s) is counted and
// ignored. A value is fresh for kFreshS after its frame; after that the port has none (the AHRS
// falls back to ahrs.airspeed_kt, or to no airspeed), and the loss is counted once.
#pragma once

#include <cstdint>

#include "interfaces/airspeed_port.hpp"
#include "interfaces/can_consumers.hpp"
#include "interfaces/clock_port.hpp"
#include "libraries/can_frames/can_frames.hpp"

namespace strapdown {

struct CanAirspeedCounters {
  std::uint32_t accepted = 0;
  std::uint32_t wrong_length = 0;
  std::uint32_t wrong_type = 0;
  std::uint32_t not_good = 0;      // service code != 0
  std::uint32_t out_of_range = 0;  // non-finite, < 0 or > kMaxM_s
  std::uint32_t losses = 0;        // times a fresh airspeed went stale
};

class CanAirspeedInput final : public AirspeedPort, public CanDataConsumer {
 public:
  static constexpr std::uint32_t kTrueAirspeedId = can::cas::TrueAirspeed::kFrameId;
  static constexpr double kFreshS = 1.0;   // ten of the spec's 100 ms frames missed
  static constexpr double kMaxM_s = 350.0;

  // clock: when frames arrive and when the AHRS asks (the node's schedule clock).
  explicit CanAirspeedInput(ClockPort& clock) : clock_(clock) {}

  bool consume(const CanFrame& frame) override;
  bool latest_m_s(double& out) override;

  using Counters = CanAirspeedCounters;
  const Counters& counters() const { return counters_; }
  std::uint32_t rejected() const {
    return counters_.wrong_length + counters_.wrong_type + counters_.not_good + counters_.out_of_range;
  }

 private:
  ClockPort& clock_;
  double tas_m_s_ = 0.0;
  TimeNs received_ns_ = 0;
  bool have_ = false;  // a value arrived and has not yet gone stale
  CanAirspeedCounters counters_{};
};

}  // namespace strapdown
