// can_airspeed_input: the airspeed port fed by true-airspeed frames from the bus, in the node's
// CAN profile (the DBCs' TrueAirspeed):
// - CANaerospace 316: FLOAT m/s, the spec's type; the spec's air data computer sends it every
//   100 ms. Used when the service code is 0 (the sender's "data good").
// - CAN-FIX 397 (0x18D): UINT 0.1 kn, 0-999.9, from any node; the spec asks airspeed no slower
//   than twice a second. Used when the status has neither Quality nor Failure set (the spec: "an
//   alternate means ... should be used") and Meta is 0 (1 and 2 are the parameter's Min and Max,
//   not the value: counted as `meta` and ignored, not as errors); index 0 (TAS has one). From
//   any node: two air data computers sending different airspeeds would be used in turn.
//
// A DLC other than the DBC's, a data type (CAN-FIX: an index) other than the one expected, a
// sender's "not good", a non-finite or out-of-range value (below 0 or above 350 m/s) is counted
// by reason and ignored. A value is fresh for fresh_s() after its frame; after that the port has none (the
// AHRS falls back to ahrs.airspeed_kt, or to no airspeed), and the loss is counted once.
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
  std::uint32_t wrong_type = 0;    // CANaerospace: not FLOAT
  std::uint32_t wrong_index = 0;   // CAN-FIX: an index other than 0 (TAS has one)
  std::uint32_t not_good = 0;      // CANaerospace: service code != 0; CAN-FIX: Quality or Failure set
  std::uint32_t out_of_range = 0;  // non-finite, < 0 or > kMaxM_s
  std::uint32_t meta = 0;          // CAN-FIX: a meta value (Min, Max), not the airspeed; not an error
  std::uint32_t losses = 0;        // times a fresh airspeed went stale
};

class CanAirspeedInput final : public AirspeedPort, public CanDataConsumer {
 public:
  static constexpr std::uint32_t kCanaerospaceId = can::cas::TrueAirspeed::kFrameId;
  static constexpr std::uint32_t kCanfixId = can::fix::TrueAirspeed::kFrameId;
  static constexpr double kCanaerospaceFreshS = 1.0;  // ten of the spec's 100 ms frames missed
  static constexpr double kCanfixFreshS = 1.5;        // three periods of the slowest allowed (2 Hz)
  static constexpr double kMaxM_s = 350.0;

  // clock: when frames arrive and when the AHRS asks (the node's schedule clock).
  explicit CanAirspeedInput(ClockPort& clock, can::Profile profile = can::Profile::kCanaerospace)
      : clock_(clock), profile_(profile) {}

  bool consume(const CanFrame& frame) override;
  bool latest_m_s(double& out) override;

  std::uint32_t id() const { return profile_ == can::Profile::kCanfix ? kCanfixId : kCanaerospaceId; }
  double fresh_s() const { return profile_ == can::Profile::kCanfix ? kCanfixFreshS : kCanaerospaceFreshS; }

  using Counters = CanAirspeedCounters;
  const Counters& counters() const { return counters_; }
  std::uint32_t rejected() const {
    return counters_.wrong_length + counters_.wrong_type + counters_.wrong_index + counters_.not_good +
           counters_.out_of_range;
  }

 private:
  // The frame's airspeed in m/s, or false with the reason counted.
  bool decode_canaerospace(const CanFrame& f, double& tas_m_s);
  bool decode_canfix(const CanFrame& f, double& tas_m_s);

  ClockPort& clock_;
  can::Profile profile_;
  double tas_m_s_ = 0.0;
  TimeNs received_ns_ = 0;
  bool have_ = false;  // a value arrived and has not yet gone stale
  CanAirspeedCounters counters_{};
};

}  // namespace strapdown
