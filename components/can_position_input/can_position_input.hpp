// can_position_input: the position port fed by CANaerospace GPS frames from the bus (their layout
// is dbc/strapdown-canaerospace.dbc's: GpsAircraftLatitude, GpsAircraftLongitude,
// GpsHeightAboveEllipsoid, Utc).
//
//   1036 GPS aircraft latitude   DOUBLEH+DOUBLEL | FLOAT | SHORT2 deg (the spec's types), LONG deg x 1e-7
//   1037 GPS aircraft longitude  DOUBLEH+DOUBLEL | FLOAT | SHORT deg (the spec's types), LONG deg x 1e-7
//   1038 GPS height above ellipsoid  FLOAT | SHORT2 m (the spec's), LONG mm (our choice, see README.md)
//   1200 UTC                     CHAR4 (the spec's) | UCHAR4 [hours, minutes, seconds, 0]: time of day only
// SHORT2 is the spec's analog form [value, scale]: value x scale / 32767. SHORT longitude has no
// scale in the frame: full scale 32767 = 180 deg. A DOUBLE is its two 32-bit halves in two frames
// with adjacent message codes, either order; a half whose partner never comes is replaced by the
// next one.
//
// Decoded by the data-type byte; any other type, a DLC other than 8 (every accepted frame
// carries 4 data bytes), a non-zero service code (the sender says the data is not good), a
// non-finite or out-of-range value is counted and ignored. A fix exists once latitude and
// longitude have both arrived; height defaults to the configured one until 1038 arrives.
// The date: the configured date (or the system date at start-up), advanced by one day each
// time the UTC time of day wraps past midnight (UTC carries no date).
// No GPS yet: the configured position (if any). GPS lost (no latitude/longitude for hold_s):
// the last GPS fix is dropped and the port reports no position (kNoPosition, true heading
// invalid) -- not the configured position, which the aircraft has flown away from. Until then
// the last fix is kept (a model evaluated a few km back is still right to < 0.1 deg) and
// stale() says so.
#pragma once

#include <cstdint>

#include "interfaces/can_consumers.hpp"
#include "libraries/can_frames/can_frames.hpp"
#include "interfaces/clock_port.hpp"
#include "interfaces/position_port.hpp"

namespace strapdown {

struct CanPositionCounters {
  std::uint32_t latitude = 0, longitude = 0, height = 0, utc = 0;  // accepted frames
  std::uint32_t wrong_length = 0;
  std::uint32_t wrong_type = 0;
  std::uint32_t not_good = 0;      // service code != 0
  std::uint32_t out_of_range = 0;  // non-finite or outside the physical range (or a SHORT2 scale <= 0)
  std::uint32_t day_rollovers = 0;
  std::uint32_t losses = 0;        // times the GPS fix was dropped after hold_s
};

class CanPositionInput final : public PositionPort, public CanDataConsumer {
 public:
  static constexpr std::uint32_t kLatitudeId = can::cas::GpsAircraftLatitude::kFrameId,
                                 kLongitudeId = can::cas::GpsAircraftLongitude::kFrameId,
                                 kHeightId = can::cas::GpsHeightAboveEllipsoid::kFrameId,
                                 kUtcId = can::cas::Utc::kFrameId;
  static constexpr double kDefaultHoldS = 300.0;
  static constexpr double kStaleS = 2.0;

  // configured: the fallback before any GPS fix (valid = false: none); its decimal_year and
  // alt_m are the date and height used until UTC / 1038 say otherwise. clock: when frames
  // arrive (the node's schedule clock).
  CanPositionInput(const PositionFix& configured, double date_decimal_year, ClockPort& clock,
                   double hold_s = kDefaultHoldS);

  bool consume(const CanFrame& frame) override;
  bool latest(PositionFix& out) override;

  bool has_gps() const { return have_lat_ && have_lon_ && !lost_; }
  bool stale() const { return stale_; }  // a GPS fix is in use but got no update for kStaleS
  using Counters = CanPositionCounters;
  const Counters& counters() const { return counters_; }
  std::uint32_t rejected() const {
    return counters_.wrong_length + counters_.wrong_type + counters_.not_good + counters_.out_of_range;
  }

 private:
  enum class Decoded { kValue, kPending, kRejected };
  Decoded decode_angle(const CanFrame& f, double& deg);
  // DOUBLEH / DOUBLEL: the two halves of a double arrive in two frames; a value exists once both
  // have, with adjacent message codes (one frame apart: not halves of different values).
  struct DoubleHalves {
    std::uint32_t high = 0, low = 0;
    int high_code = -1, low_code = -1;  // message code of the frame, -1: none held
  };
  Decoded take_half(DoubleHalves& halves, bool high, std::uint32_t bits, int message_code, double& value);
  void check_age(TimeNs now_ns);

  PositionFix configured_;
  double decimal_year_;
  ClockPort& clock_;
  TimeNs hold_ns_;
  double lat_deg_ = 0, lon_deg_ = 0, alt_m_ = 0;
  bool have_lat_ = false, have_lon_ = false;
  TimeNs lat_ns_ = 0, lon_ns_ = 0;
  bool lost_ = false;
  bool stale_ = false;
  int last_utc_s_ = -1;
  DoubleHalves lat_halves_, lon_halves_;
  CanPositionCounters counters_{};
};

}  // namespace strapdown
