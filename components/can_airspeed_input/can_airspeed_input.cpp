#include "components/can_airspeed_input/can_airspeed_input.hpp"

#include <cmath>

namespace strapdown {
namespace {
constexpr double kM_sPerKnot = 1852.0 / 3600.0;

// Called once the frame's DLC is the DBC's, so every signal of it fits.
double get(const can::SignalSpec& signal, const CanFrame& f) {
  return can::decode_signal(signal.layout, f.data.data(), f.dlc).value_or(0.0);
}
}  // namespace

bool CanAirspeedInput::decode_canaerospace(const CanFrame& f, double& tas_m_s) {
  using Tas = can::cas::TrueAirspeed;
  if (f.dlc != Tas::kFrame.dlc) {
    ++counters_.wrong_length;
    return false;
  }
  if (static_cast<int>(get(Tas::kServiceCode, f)) != 0) {
    ++counters_.not_good;
    return false;
  }
  if (static_cast<int>(get(Tas::kDataType, f)) != can::data_type::kFloat) {
    ++counters_.wrong_type;
    return false;
  }
  tas_m_s = get(Tas::kTrueAirspeedFloat, f);
  return true;
}

bool CanAirspeedInput::decode_canfix(const CanFrame& f, double& tas_m_s) {
  using Tas = can::fix::TrueAirspeed;
  if (f.dlc != Tas::kFrame.dlc) {
    ++counters_.wrong_length;
    return false;
  }
  if (get(Tas::kMeta, f) != 0.0) {  // the parameter's Min or Max, in the same units: not the value
    ++counters_.meta;
    return false;
  }
  if (get(Tas::kIndex, f) != 0.0) {
    ++counters_.wrong_index;
    return false;
  }
  if (get(Tas::kQuality, f) != 0.0 || get(Tas::kFailure, f) != 0.0) {
    ++counters_.not_good;
    return false;
  }
  tas_m_s = get(Tas::kTrueAirspeed, f) * kM_sPerKnot;
  return true;
}

bool CanAirspeedInput::consume(const CanFrame& f) {
  if (f.id != id()) return false;
  double tas_m_s = 0.0;
  const bool decoded = profile_ == can::Profile::kCanfix ? decode_canfix(f, tas_m_s) : decode_canaerospace(f, tas_m_s);
  if (!decoded) return true;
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
  if (clock_.now_ns() - received_ns_ > from_seconds(fresh_s())) {
    have_ = false;
    ++counters_.losses;
    return false;
  }
  out = tas_m_s_;
  return true;
}

}  // namespace strapdown
