#include "components/can_position_input/can_position_input.hpp"

#include <bit>
#include <cmath>

#include "libraries/can_codec/can_codec.hpp"

namespace strapdown {
namespace {
constexpr double kDaysPerYear = 365.2425;

std::uint32_t be32(const CanFrame& f) {
  return (static_cast<std::uint32_t>(f.data[4]) << 24) | (static_cast<std::uint32_t>(f.data[5]) << 16) |
         (static_cast<std::uint32_t>(f.data[6]) << 8) | f.data[7];
}
}  // namespace

CanPositionInput::CanPositionInput(const PositionFix& configured, double date_decimal_year, ClockPort& clock,
                                   double hold_s)
    : configured_(configured),
      decimal_year_(date_decimal_year),
      clock_(clock),
      hold_ns_(from_seconds(hold_s)),
      alt_m_(configured.alt_m) {}

// FLOAT: the IEEE-754 bits (never a numeric cast); LONG: degrees x 1e-7.
bool CanPositionInput::decode_angle(const CanFrame& f, double& deg) {
  const std::uint32_t raw = be32(f);
  if (f.data[1] == can::data_type::kFloat) {
    deg = static_cast<double>(std::bit_cast<float>(raw));
  } else if (f.data[1] == can::data_type::kLong) {
    deg = static_cast<double>(static_cast<std::int32_t>(raw)) * 1e-7;
  } else {
    ++counters_.wrong_type;
    return false;
  }
  return true;
}

bool CanPositionInput::consume(const CanFrame& f) {
  if (f.id != kLatitudeId && f.id != kLongitudeId && f.id != kHeightId && f.id != kUtcId) return false;
  if (f.dlc != 8) {
    ++counters_.wrong_length;
    return true;
  }
  if (f.data[2] != 0) {
    ++counters_.not_good;
    return true;
  }
  const TimeNs now_ns = clock_.now_ns();
  if (f.id == kUtcId) {
    if (f.data[1] != can::data_type::kUchar4) {
      ++counters_.wrong_type;
      return true;
    }
    const int h = f.data[4], m = f.data[5], s = f.data[6];
    if (h > 23 || m > 59 || s > 60) {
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
    if (f.data[1] == can::data_type::kFloat) {
      alt_m = static_cast<double>(std::bit_cast<float>(be32(f)));
    } else if (f.data[1] == can::data_type::kLong) {
      alt_m = static_cast<double>(static_cast<std::int32_t>(be32(f))) * 1e-3;  // millimetres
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
  if (!decode_angle(f, deg)) return true;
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
