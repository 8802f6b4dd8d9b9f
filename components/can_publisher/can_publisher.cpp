#include "components/can_publisher/can_publisher.hpp"

#include <cmath>

#include "interfaces/frames.hpp"

namespace strapdown {

using can::Quantity;

DataStatus attitude_status(const AttitudeSolution& s) {
  if (s.attitude_valid) return DataStatus::kGood;
  if (s.flags & flag::kAccFaults) return DataStatus::kSensorFault;
  if (s.flags & flag::kNoSample) return DataStatus::kNoSample;
  return DataStatus::kInvalid;
}

DataStatus heading_status(const AttitudeSolution& s) {
  if (s.heading_valid) return DataStatus::kGood;
  // The first reason in this order is the one reported; every reason is in the status frame.
  if (s.flags & (flag::kMagFaults | flag::kAccFaults)) return DataStatus::kSensorFault;
  if (s.flags & flag::kNoSample) return DataStatus::kNoSample;
  if (s.flags & flag::kPitchLimit) return DataStatus::kPitchLimit;
  if (s.flags & flag::kBlackout) return DataStatus::kBlackout;
  if (s.flags & flag::kMagDisturbance) return DataStatus::kMagDisturbance;
  if (s.flags & (flag::kAccelGate | flag::kTurnGate | flag::kHoldOff)) return DataStatus::kAccelOrTurn;
  return DataStatus::kInvalid;
}

DataStatus variation_status(const AttitudeSolution& s) {
  if (s.flags & flag::kNoPosition) return DataStatus::kNoPosition;
  if (s.flags & flag::kModelExpired) return DataStatus::kModelExpired;
  return DataStatus::kGood;
}

DataStatus true_heading_status(const AttitudeSolution& s) {
  if (s.heading_true_valid) return DataStatus::kGood;
  if (!s.heading_valid) return heading_status(s);
  const DataStatus v = variation_status(s);
  return v == DataStatus::kGood ? DataStatus::kInvalid : v;
}

DataStatus status_for(Quantity q, const AttitudeSolution& s) {
  switch (q) {
    case Quantity::kAccLongitudinal_g:
    case Quantity::kAccLateral_g:
    case Quantity::kAccNormal_g:
    case Quantity::kPitch_deg:
    case Quantity::kRoll_deg:
      return attitude_status(s);
    case Quantity::kHeading180_deg:
    case Quantity::kHeadingRate_deg_s:
    case Quantity::kHeadingMag_deg:
      return heading_status(s);
    case Quantity::kDeclination_deg:
      return variation_status(s);
    case Quantity::kHeadingTrue180_deg:
      return true_heading_status(s);
    default:
      return DataStatus::kGood;
  }
}

CanfixStatusBits canfix_bits(DataStatus status) {
  switch (status) {
    case DataStatus::kGood:
      return {};
    // Known bad: do not display.
    case DataStatus::kSensorFault:
    case DataStatus::kNoSample:
    case DataStatus::kPitchLimit:
    case DataStatus::kBlackout:
    case DataStatus::kInvalid:
      return {false, true};
    // Computed from good sensors but the conditions make it doubtful.
    default:
      return {true, false};
  }
}

namespace {

double value_of(Quantity q, const AttitudeSolution& s, can::Profile profile) {
  switch (q) {
    case Quantity::kAccLongitudinal_g: return s.acc_g.x();
    case Quantity::kAccLateral_g: return s.acc_g.y();
    case Quantity::kAccNormal_g: return -s.acc_g.z();  // body z is down; the bus wants up +
    case Quantity::kPitch_deg: return s.pitch_deg;
    case Quantity::kRoll_deg: return wrap_180(s.roll_deg);
    case Quantity::kHeading180_deg: return wrap_180(s.heading_mag_deg);
    case Quantity::kHeadingRate_deg_s: return s.heading_rate_deg_s;
    case Quantity::kHeadingMag_deg: {
      // CAN-FIX carries 0.1 deg up to 359.9: 359.97 is 0.0 on that grid, not a clamped 359.9.
      const double h = wrap_360(s.heading_mag_deg);
      return (profile == can::Profile::kCanfix && h >= 359.95) ? 0.0 : h;
    }
    case Quantity::kDeclination_deg: return s.declination_deg;
    case Quantity::kHeadingTrue180_deg: return wrap_180(s.heading_true_deg);
    default: return 0.0;
  }
}

void put(const can::SignalSpec& signal, double value, CanFrame& frame) {
  can::encode_signal(signal.layout, value, frame.data.data(), frame.dlc);
}

}  // namespace

CanPublisher::CanPublisher(can::Profile profile, std::uint8_t node_id, CanPort& port, ClockPort& clock, TimeNs tick_ns)
    : profile_(profile), node_id_(node_id), port_(port), clock_(clock), tick_ns_(tick_ns > 0 ? tick_ns : 1) {
  for (const can::MessageSpec& m : can::profile_messages(profile)) {
    if (m.cycle_ms == 0 || count_ == kMaxMessages) continue;
    Slot& slot = slots_[count_++];
    slot.spec = &m;
    slot.id = m.id;
    if (profile == can::Profile::kCanfix && m.quantity == Quantity::kStatusFlags) {
      slot.id = can::kCanfixNodeSpecificBase + node_id;  // node-specific: 1760 + our node ID
    }
    slot.interval_ns = static_cast<TimeNs>(m.cycle_ms) * kNsPerMs;
  }
}

bool CanPublisher::set_interval_ms(std::uint32_t can_id, std::int32_t interval_ms) {
  const TimeNs interval_ns = static_cast<TimeNs>(interval_ms) * kNsPerMs;
  if (interval_ms > 32767 || interval_ns < tick_ns_) return false;
  for (std::size_t i = 0; i < count_; ++i) {
    Slot& slot = slots_[i];
    if (slot.id != can_id) continue;
    slot.interval_ns = interval_ns;
    if (slot.sent_once) slot.next_due_ns = slot.last_sent_ns + interval_ns;
    return true;
  }
  return false;
}

std::optional<std::uint32_t> CanPublisher::interval_ms(std::uint32_t can_id) const {
  for (std::size_t i = 0; i < count_; ++i) {
    if (slots_[i].id == can_id) return static_cast<std::uint32_t>(slots_[i].interval_ns / kNsPerMs);
  }
  return std::nullopt;
}

void CanPublisher::publish(const AttitudeSolution& solution, const NodeStatus& status) {
  const TimeNs now_ns = clock_.now_ns();
  if (!started_) {
    for (std::size_t i = 0; i < count_; ++i) {
      slots_[i].next_due_ns = now_ns + (static_cast<TimeNs>(i) * tick_ns_) % slots_[i].interval_ns;
    }
    started_ = true;
  }
  // Half a tick of slack: a call that comes a hair early still counts as on time.
  const TimeNs horizon_ns = now_ns + tick_ns_ / 2;
  for (std::size_t i = 0; i < count_; ++i) {
    Slot& slot = slots_[i];
    if (slot.next_due_ns > horizon_ns) continue;
    CanFrame frame;
    frame.id = slot.id;
    build(slot, solution, status, frame);
    const CanSendResult result = port_.send(frame);
    if (result == CanSendResult::kOk) {
      ++counters_.sent_count;
    } else {
      ++counters_.dropped_count;
    }
    ++slot.message_code;  // wraps 255 -> 0 by its type
    slot.last_sent_ns = now_ns;
    slot.sent_once = true;
    slot.next_due_ns += slot.interval_ns;
    // Fell behind by more than an interval (a stall): re-anchor rather than send a burst.
    if (slot.next_due_ns <= now_ns) slot.next_due_ns = now_ns + slot.interval_ns;
  }
}

void CanPublisher::build(const Slot& slot, const AttitudeSolution& s, const NodeStatus& status, CanFrame& frame) const {
  const can::MessageSpec& m = *slot.spec;
  const std::span<const can::SignalSpec> sig = m.signals;
  frame.dlc = m.dlc;
  const CanPortCounters port = port_.counters();
  const std::uint32_t tx_drops = port.tx_drop_full + port.tx_error;
  const std::uint32_t rx_errors = port.rx_error_frames + port.rx_overflow_drops + counters_.rx_malformed_count;

  if (profile_ == can::Profile::kCanaerospace) {
    // Bytes 0-3 of every frame: node ID, data type, service code, message code.
    put(sig[0], node_id_, frame);
    put(sig[3], slot.message_code, frame);
    if (m.quantity == Quantity::kStatusFlags) {
      put(sig[1], can::data_type::kUlong, frame);
      for (std::size_t n = 4; n < sig.size(); ++n) {
        put(sig[n], (s.flags >> (n - 4)) & 1u, frame);
      }
    } else if (m.quantity == Quantity::kStatusCounters) {
      put(sig[1], can::data_type::kUchar4, frame);
      put(sig[4], tx_drops & 0xFFu, frame);
      put(sig[5], rx_errors & 0xFFu, frame);
      put(sig[6], port.bus_off & 0xFFu, frame);
      put(sig[7], status.overrun ? 1 : 0, frame);
      put(sig[8], status.queue_overflow ? 1 : 0, frame);
      put(sig[9], s.heading_valid ? 1 : 0, frame);
      put(sig[10], s.attitude_valid ? 1 : 0, frame);
      put(sig[11], s.heading_true_valid ? 1 : 0, frame);
    } else {
      const double value = value_of(m.quantity, s, profile_);
      DataStatus code = status_for(m.quantity, s);
      if (code == DataStatus::kGood && !std::isfinite(value)) code = DataStatus::kInvalid;
      put(sig[1], can::data_type::kFloat, frame);
      put(sig[2], static_cast<double>(code), frame);
      put(sig[4], value, frame);
    }
    return;
  }

  // CAN-FIX
  if (m.quantity == Quantity::kStatusFlags) {
    put(sig[0], 6, frame);  // control code 6: node status
    std::size_t n = 1;
    for (; n < sig.size() && sig[n].layout.length_bits == 1 && sig[n].unit.empty() && n <= 23; ++n) {
      put(sig[n], (s.flags >> (n - 1)) & 1u, frame);
    }
    put(*m.find("CanTxDropCount"), tx_drops & 0xFFu, frame);
    put(*m.find("CanRxErrorCount"), rx_errors & 0xFFu, frame);
    put(*m.find("CanBusOffCount"), port.bus_off & 0xFFu, frame);
    put(*m.find("OverrunActive"), status.overrun ? 1 : 0, frame);
    put(*m.find("QueueOverflowActive"), status.queue_overflow ? 1 : 0, frame);
    put(*m.find("HeadingValid"), s.heading_valid ? 1 : 0, frame);
    put(*m.find("AttitudeValid"), s.attitude_valid ? 1 : 0, frame);
    put(*m.find("TrueHeadingValid"), s.heading_true_valid ? 1 : 0, frame);
    return;
  }
  const double value = value_of(m.quantity, s, profile_);
  DataStatus code = status_for(m.quantity, s);
  if (code == DataStatus::kGood && !std::isfinite(value)) code = DataStatus::kInvalid;
  const CanfixStatusBits bits = canfix_bits(code);
  put(sig[0], node_id_, frame);
  put(sig[1], 0, frame);  // index 0
  put(sig[3], bits.quality ? 1 : 0, frame);
  put(sig[4], bits.failure ? 1 : 0, frame);
  put(sig[6], value, frame);
}

}  // namespace strapdown
