#include "components/can_position_input/can_position_input.hpp"

#include <bit>
#include <cmath>

#include "libraries/can_frames/can_frames.hpp"

namespace strapdown {
namespace {
constexpr double kDaysPerYear = 365.2425;

namespace cas = can::cas;
using Latitude = cas::GpsAircraftLatitude;
using Longitude = cas::GpsAircraftLongitude;
using Height = cas::GpsHeightAboveEllipsoid;
using Utc = cas::Utc;

// Called once the frame's DLC is the DBC's, so every signal of it fits.
double get(const can::SignalSpec& signal, const CanFrame& f) {
  return can::decode_signal(signal.layout, f.data.data(), f.dlc).value_or(0.0);
}
int get_int(const can::SignalSpec& signal, const CanFrame& f) { return static_cast<int>(get(signal, f)); }
}  // namespace

CanPositionInput::CanPositionInput(const PositionFix& configured, double date_decimal_year, ClockPort& clock,
                                   double hold_s)
    : configured_(configured),
      decimal_year_(date_decimal_year),
      clock_(clock),
      hold_ns_(from_seconds(hold_s)),
      alt_m_(configured.alt_m) {}

CanPositionInput::Decoded CanPositionInput::take_half(DoubleHalves& h, bool high, std::uint32_t bits,
                                                      int message_code, double& value) {
  (high ? h.high : h.low) = bits;
  (high ? h.high_code : h.low_code) = message_code;
  if (h.high_code < 0 || h.low_code < 0) return Decoded::kPending;
  const int apart = (h.high_code - h.low_code + 256) % 256;
  if (apart != 1 && apart != 255) return Decoded::kPending;  // not one frame apart: wait for a partner
  value = std::bit_cast<double>((static_cast<std::uint64_t>(h.high) << 32) | h.low);
  h = DoubleHalves{};
  return Decoded::kValue;
}

// By the data type (the DBC multiplexes the value on it), each as the DBC lays it out: FLOAT (the
// IEEE-754 bits, never a numeric cast), DOUBLEH/DOUBLEL halves, SHORT2 [value, scale] (latitude),
// SHORT at 180/32767 deg (longitude), LONG degrees x 1e-7.
CanPositionInput::Decoded CanPositionInput::decode_angle(const CanFrame& f, double& deg) {
  const bool latitude = f.id == kLatitudeId;
  const int type = get_int(latitude ? Latitude::kDataType : Longitude::kDataType, f);
  const int message_code = get_int(latitude ? Latitude::kMessageCode : Longitude::kMessageCode, f);
  if (type == can::data_type::kFloat) {
    deg = get(latitude ? Latitude::kLatitudeFloat : Longitude::kLongitudeFloat, f);
  } else if (type == can::data_type::kLong) {
    deg = get(latitude ? Latitude::kLatitudeLong : Longitude::kLongitudeLong, f);
  } else if (type == can::data_type::kDoubleH || type == can::data_type::kDoubleL) {
    const bool high = type == can::data_type::kDoubleH;
    const can::SignalSpec& half = latitude ? (high ? Latitude::kLatitudeDoubleHigh : Latitude::kLatitudeDoubleLow)
                                           : (high ? Longitude::kLongitudeDoubleHigh : Longitude::kLongitudeDoubleLow);
    return take_half(latitude ? lat_halves_ : lon_halves_, high, static_cast<std::uint32_t>(get(half, f)),
                     message_code, deg);
  } else if (latitude && type == can::data_type::kShort2) {
    const double scale = get(Latitude::kLatitudeShort2Scale, f);
    if (scale <= 0) {
      ++counters_.out_of_range;
      return Decoded::kRejected;
    }
    deg = get(Latitude::kLatitudeShort2Value, f) * scale / 32767.0;
  } else if (!latitude && type == can::data_type::kShort) {
    deg = get(Longitude::kLongitudeShort, f);
  } else {
    ++counters_.wrong_type;
    return Decoded::kRejected;
  }
  return Decoded::kValue;
}

bool CanPositionInput::consume(const CanFrame& f) {
  if (f.id != kLatitudeId && f.id != kLongitudeId && f.id != kHeightId && f.id != kUtcId) return false;
  const can::MessageSpec& message = f.id == kLatitudeId    ? Latitude::kFrame
                                   : f.id == kLongitudeId ? Longitude::kFrame
                                   : f.id == kHeightId    ? Height::kFrame
                                                          : Utc::kFrame;
  if (f.dlc != message.dlc) {
    ++counters_.wrong_length;
    return true;
  }
  // Every signal of the frame fits now. The service code: the sender's word on its data.
  const can::SignalSpec& service_code = f.id == kLatitudeId    ? Latitude::kServiceCode
                                        : f.id == kLongitudeId ? Longitude::kServiceCode
                                        : f.id == kHeightId    ? Height::kServiceCode
                                                               : Utc::kServiceCode;
  if (get_int(service_code, f) != 0) {
    ++counters_.not_good;
    return true;
  }
  const TimeNs now_ns = clock_.now_ns();
  if (f.id == kUtcId) {
    const int type = get_int(Utc::kDataType, f);
    if (type != can::data_type::kUchar4 && type != can::data_type::kChar4) {
      ++counters_.wrong_type;
      return true;
    }
    const bool signed_chars = type == can::data_type::kChar4;
    const int h = get_int(signed_chars ? Utc::kUtcHoursChar4 : Utc::kUtcHours, f);
    const int m = get_int(signed_chars ? Utc::kUtcMinutesChar4 : Utc::kUtcMinutes, f);
    const int s = get_int(signed_chars ? Utc::kUtcSecondsChar4 : Utc::kUtcSeconds, f);
    if (h < 0 || m < 0 || s < 0 || h > 23 || m > 59 || s > 60) {
      ++counters_.out_of_range;
      return true;
    }
    const int tod_s = h * 3600 + m * 60 + s;
    // A wrap past midnight: the time of day falls by more than half a day.
    if (last_utc_s_ >= 0 && tod_s + 43200 < last_utc_s_) {
      decimal_year_ += 1.0 / kDaysPerYear;
      ++counters_.day_rollovers;
    }
    last_utc_s_ = tod_s;
    ++counters_.utc;
    return true;
  }
  if (f.id == kHeightId) {
    double alt_m = 0.0;
    const int type = get_int(Height::kDataType, f);
    if (type == can::data_type::kFloat) {
      alt_m = get(Height::kHeightFloat, f);
    } else if (type == can::data_type::kLong) {
      alt_m = get(Height::kHeightLong, f);  // millimetres
    } else if (type == can::data_type::kShort2) {
      const double scale = get(Height::kHeightShort2Scale, f);
      alt_m = scale > 0 ? get(Height::kHeightShort2Value, f) * scale / 32767.0 : std::nan("");  // no scale: out of range
    } else {
      ++counters_.wrong_type;
      return true;
    }
    if (!std::isfinite(alt_m) || alt_m < -1000.0 || alt_m > 100000.0) {
      ++counters_.out_of_range;
      return true;
    }
    alt_m_ = alt_m;
    ++counters_.height;
    return true;
  }
  double deg = 0.0;
  if (decode_angle(f, deg) != Decoded::kValue) return true;
  if (f.id == kLatitudeId) {
    if (!std::isfinite(deg) || deg < -90.0 || deg > 90.0) {
      ++counters_.out_of_range;
      return true;
    }
    lat_deg_ = deg;
    lat_ns_ = now_ns;
    have_lat_ = true;
    ++counters_.latitude;
  } else {
    if (!std::isfinite(deg) || deg < -180.0 || deg > 360.0) {
      ++counters_.out_of_range;
      return true;
    }
    lon_deg_ = deg > 180.0 ? deg - 360.0 : deg;
    lon_ns_ = now_ns;
    have_lon_ = true;
    ++counters_.longitude;
  }
  if (have_lat_ && have_lon_) lost_ = false;  // a fresh pair ends a loss
  return true;
}

void CanPositionInput::check_age(TimeNs now_ns) {
  if (!have_lat_ || !have_lon_ || lost_) {
    stale_ = false;
    return;
  }
  const TimeNs oldest_ns = lat_ns_ < lon_ns_ ? lat_ns_ : lon_ns_;
  const TimeNs age_ns = now_ns - oldest_ns;
  if (age_ns > hold_ns_) {
    lost_ = true;
    have_lat_ = have_lon_ = false;  // a new fix needs both again
    stale_ = false;
    ++counters_.losses;
    return;
  }
  stale_ = age_ns > from_seconds(kStaleS);
}

bool CanPositionInput::latest(PositionFix& out) {
  check_age(clock_.now_ns());
  if (have_lat_ && have_lon_ && !lost_) {
    out.lat_deg = lat_deg_;
    out.lon_deg = lon_deg_;
    out.alt_m = alt_m_;
    out.decimal_year = decimal_year_;
    out.valid = true;
    return true;
  }
  if (counters_.losses > 0 || !configured_.valid) return false;  // lost: not the configured place
  out = configured_;
  out.decimal_year = decimal_year_;
  out.alt_m = counters_.height > 0 ? alt_m_ : configured_.alt_m;
  return true;
}

}  // namespace strapdown
