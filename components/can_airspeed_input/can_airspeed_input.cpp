#include "components/can_airspeed_input/can_airspeed_input.hpp"

#include <cmath>

namespace strapdown {
namespace {
using Tas = can::cas::TrueAirspeed;

// Called once the frame's DLC is the DBC's, so every signal of it fits.
double get(const can::SignalSpec& signal, const CanFrame& f) {
  return can::decode_signal(signal.layout, f.data.data(), f.dlc).value_or(0.0);
}
}  // namespace

bool CanAirspeedInput::consume(const CanFrame& f) {
  if (f.id != kTrueAirspeedId) return false;
  if (f.dlc != Tas::kFrame.dlc) {
    ++counters_.wrong_length;
    return true;
  }
  if (static_cast<int>(get(Tas::kServiceCode, f)) != 0) {
    ++counters_.not_good;
    return true;
  }
  if (static_cast<int>(get(Tas::kDataType, f)) != can::data_type::kFloat) {
    ++counters_.wrong_type;
    return true;
  }
  const double tas_m_s = get(Tas::kTrueAirspeedFloat, f);
  if (!std::isfinite(tas_m_s) || tas_m_s < 0.0 || tas_m_s > kMaxM_s) {
    ++counters_.out_of_range;
    return true;
  }
  tas_m_s_ = tas_m_s;
  received_ns_ = clock_.now_ns();
  have_ = true;
  ++counters_.accepted;
  return true;
}

bool CanAirspeedInput::latest_m_s(double& out) {
  if (!have_) return false;
  if (clock_.now_ns() - received_ns_ > from_seconds(kFreshS)) {
    have_ = false;
    ++counters_.losses;
    return false;
  }
  out = tas_m_s_;
  return true;
}

}  // namespace strapdown
