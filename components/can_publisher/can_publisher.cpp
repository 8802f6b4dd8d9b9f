#include "components/can_publisher/can_publisher.hpp"

#include <algorithm>
#include <cmath>

#include "interfaces/frames.hpp"

namespace strapdown {

DataStatus attitude_status(const AttitudeSolution& s) {
  if (s.attitude_valid) return DataStatus::kGood;
  if (s.flags & flag::kAccFaults) return DataStatus::kSensorFault;
  if (s.flags & flag::kNoSample) return DataStatus::kNoSample;
  // Compass-only: the accelerometer is no vertical while accelerated or turning, or in the hold
  // after (accel_monitor); a coordinated turn reads wings level, so this is never sent as good.
  if (s.flags & (flag::kAccelGate | flag::kTurnGate | flag::kHoldOff)) return DataStatus::kAccelOrTurn;
  return DataStatus::kInvalid;
}

// The body accelerations are measurements, good whenever the accelerometer is: a turn makes
// the attitude doubtful, not the g it reads.
DataStatus acceleration_status(const AttitudeSolution& s) {
  if (s.flags & flag::kAccFaults) return DataStatus::kSensorFault;
  if (s.flags & flag::kNoSample) return DataStatus::kNoSample;
  if (!s.acc_g.allFinite()) return DataStatus::kInvalid;
  return DataStatus::kGood;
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

// Body rates are the gyro's own measurement (less the AHRS's bias estimate): good whenever the
// gyro is, in turns too.
DataStatus body_rate_status(const AttitudeSolution& s) {
  if (!s.gyro_present || (s.flags & flag::kGyroFaults)) return DataStatus::kSensorFault;
  if (s.flags & flag::kNoSample) return DataStatus::kNoSample;
  return DataStatus::kGood;
}

bool needs_gyro(Quantity q) {
  return q == Quantity::kPitchRate_deg_s || q == Quantity::kRollRate_deg_s || q == Quantity::kYawRate_deg_s;
}

DataStatus status_for(Quantity q, const AttitudeSolution& s) {
  switch (q) {
    case Quantity::kPitchRate_deg_s:
    case Quantity::kRollRate_deg_s:
    case Quantity::kYawRate_deg_s:
      return body_rate_status(s);
    case Quantity::kAccLongitudinal_g:
    case Quantity::kAccLateral_g:
    case Quantity::kAccNormal_g:
      return acceleration_status(s);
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

namespace cas = can::cas;
namespace fix = can::fix;

template <class M>
constexpr PublishedFrame cas_frame(Quantity quantity, const can::SignalSpec* value) {
  return {&M::kFrame, quantity, value, &M::kNodeId, &M::kDataType, &M::kServiceCode, &M::kMessageCode,
          nullptr, nullptr, nullptr};
}
template <class M>
constexpr PublishedFrame fix_frame(Quantity quantity, const can::SignalSpec* value) {
  return {&M::kFrame, quantity, value, &M::kNodeId, nullptr, nullptr, nullptr, &M::kIndex, &M::kQuality, &M::kFailure};
}

// Each pipeline flag and the status signal that carries it (both profiles name them alike).
struct FlagSignal {
  const can::SignalSpec* signal;
  FlagWord bit;
};
constexpr std::array kCanaerospaceFrames{
    cas_frame<cas::BodyLongitudinalAcceleration>(Quantity::kAccLongitudinal_g,
                                                 &cas::BodyLongitudinalAcceleration::kBodyLongitudinalAcceleration),
    cas_frame<cas::BodyLateralAcceleration>(Quantity::kAccLateral_g, &cas::BodyLateralAcceleration::kBodyLateralAcceleration),
    cas_frame<cas::BodyNormalAcceleration>(Quantity::kAccNormal_g, &cas::BodyNormalAcceleration::kBodyNormalAcceleration),
    cas_frame<cas::BodyPitchRate>(Quantity::kPitchRate_deg_s, &cas::BodyPitchRate::kBodyPitchRate),
    cas_frame<cas::BodyRollRate>(Quantity::kRollRate_deg_s, &cas::BodyRollRate::kBodyRollRate),
    cas_frame<cas::BodyYawRate>(Quantity::kYawRate_deg_s, &cas::BodyYawRate::kBodyYawRate),
    cas_frame<cas::BodyPitchAngle>(Quantity::kPitch_deg, &cas::BodyPitchAngle::kBodyPitchAngle),
    cas_frame<cas::BodyRollAngle>(Quantity::kRoll_deg, &cas::BodyRollAngle::kBodyRollAngle),
    cas_frame<cas::HeadingAngle>(Quantity::kHeading180_deg, &cas::HeadingAngle::kHeadingAngle),
    cas_frame<cas::HeadingRate>(Quantity::kHeadingRate_deg_s, &cas::HeadingRate::kHeadingRate),
    cas_frame<cas::MagneticHeading>(Quantity::kHeadingMag_deg, &cas::MagneticHeading::kMagneticHeading),
    cas_frame<cas::MagneticVariation>(Quantity::kDeclination_deg, &cas::MagneticVariation::kMagneticVariation),
    cas_frame<cas::TrueHeading>(Quantity::kHeadingTrue180_deg, &cas::TrueHeading::kTrueHeading),
    cas_frame<cas::StrapdownStatusFlags>(Quantity::kStatusFlags, nullptr),
    cas_frame<cas::StrapdownStatusCounters>(Quantity::kStatusCounters, nullptr),
    cas_frame<cas::StrapdownOutages>(Quantity::kStatusOutages, nullptr),
};

constexpr std::array kCanfixFrames{
    fix_frame<fix::PitchAngle>(Quantity::kPitch_deg, &fix::PitchAngle::kPitchAngle),
    fix_frame<fix::RollAngle>(Quantity::kRoll_deg, &fix::RollAngle::kRollAngle),
    fix_frame<fix::Heading>(Quantity::kHeadingMag_deg, &fix::Heading::kHeading),
    fix_frame<fix::NormalAcceleration>(Quantity::kAccNormal_g, &fix::NormalAcceleration::kNormalAcceleration),
    fix_frame<fix::LateralAcceleration>(Quantity::kAccLateral_g, &fix::LateralAcceleration::kLateralAcceleration),
    fix_frame<fix::LongitudinalAcceleration>(Quantity::kAccLongitudinal_g,
                                             &fix::LongitudinalAcceleration::kLongitudinalAcceleration),
    fix_frame<fix::PitchRate>(Quantity::kPitchRate_deg_s, &fix::PitchRate::kPitchRate),
    fix_frame<fix::RollRate>(Quantity::kRollRate_deg_s, &fix::RollRate::kRollRate),
    fix_frame<fix::YawRate>(Quantity::kYawRate_deg_s, &fix::YawRate::kYawRate),
    fix_frame<fix::TurnRate>(Quantity::kHeadingRate_deg_s, &fix::TurnRate::kTurnRate),
    // Node status, one parameter per message (the spec's layout: type in bytes 1-2).
    PublishedFrame{&fix::NodeSpecific::kFrame, Quantity::kStatusFlags},
    PublishedFrame{&fix::NodeSpecific::kFrame, Quantity::kStatusTxErrors},
    PublishedFrame{&fix::NodeSpecific::kFrame, Quantity::kStatusRxErrors},
    PublishedFrame{&fix::NodeSpecific::kFrame, Quantity::kStatusRxOverruns},
    PublishedFrame{&fix::NodeSpecific::kFrame, Quantity::kStatusFlagWord},
    PublishedFrame{&fix::NodeSpecific::kFrame, Quantity::kStatusOutages},
    PublishedFrame{&fix::NodeSpecific::kFrame, Quantity::kStatusLongestOutage},
};
static_assert(kCanaerospaceFrames.size() <= CanPublisher::kMaxMessages && kCanfixFrames.size() <= CanPublisher::kMaxMessages,
              "the slot table holds every published frame: none may be left out silently");


// The CAN-FIX status word (type 0, WORD: 0 = good, one error per bit). Bits 0-12 are the
// sensor and acquisition flags at their flags.hpp positions; 13 uncalibrated; 14 a timing fault
// (overrun or queue overflow); 15 the heading held invalid by a flight condition. Not in the
// word: caution (advisory), model expired / no position (true heading and declination, which
// this profile does not send).
using NodeSpecific = fix::NodeSpecific;
constexpr std::array<FlagSignal, 13> kFixStatusWordFlags{{
    {&NodeSpecific::kStatusMagSaturated, flag::kMagSaturated},   {&NodeSpecific::kStatusMagNotFinite, flag::kMagNotFinite},
    {&NodeSpecific::kStatusMagStuck, flag::kMagStuck},           {&NodeSpecific::kStatusMagOutOfRange, flag::kMagOutOfRange},
    {&NodeSpecific::kStatusAccSaturated, flag::kAccSaturated},   {&NodeSpecific::kStatusAccNotFinite, flag::kAccNotFinite},
    {&NodeSpecific::kStatusAccStuck, flag::kAccStuck},           {&NodeSpecific::kStatusAccOutOfRange, flag::kAccOutOfRange},
    {&NodeSpecific::kStatusTempInvalid, flag::kTempInvalid},     {&NodeSpecific::kStatusStrapFault, flag::kStrapFault},
    {&NodeSpecific::kStatusAdcFault, flag::kAdcFault},           {&NodeSpecific::kStatusOffsetDrift, flag::kOffsetDrift},
    {&NodeSpecific::kStatusNoSample, flag::kNoSample}}};
constexpr FlagWord kHeadingConditions = flag::kPitchLimit | flag::kAccelGate | flag::kTurnGate | flag::kHoldOff |
                                        flag::kMagDisturbance | flag::kBlackout;
constexpr std::uint8_t kControlCodeNodeStatus = 6;
// The node status types of the spec's table (statusparameters) this node sends; 256 and up are
// device defined: 256 is the whole flag word (interfaces/flags.hpp), as CANaerospace 1800 has it;
// 257 and 258 the outages (count, longest in ms), as CANaerospace 1802 has them.
constexpr std::uint16_t kStatusTypeWord = 0, kStatusTypeTxErrors = 5, kStatusTypeRxErrors = 6,
                        kStatusTypeRxOverruns = 7, kStatusTypeFlagWord = 256, kStatusTypeOutages = 257,
                        kStatusTypeLongestOutage = 258;

// Flags 0-22: the compass pipeline's.
template <class M>
constexpr std::array<FlagSignal, 23> compass_flag_signals() {
  return {{{&M::kMagSaturated, flag::kMagSaturated},     {&M::kMagNotFinite, flag::kMagNotFinite},
           {&M::kMagStuck, flag::kMagStuck},             {&M::kMagOutOfRange, flag::kMagOutOfRange},
           {&M::kAccSaturated, flag::kAccSaturated},     {&M::kAccNotFinite, flag::kAccNotFinite},
           {&M::kAccStuck, flag::kAccStuck},             {&M::kAccOutOfRange, flag::kAccOutOfRange},
           {&M::kTempInvalid, flag::kTempInvalid},       {&M::kStrapFault, flag::kStrapFault},
           {&M::kAdcFault, flag::kAdcFault},             {&M::kOffsetDrift, flag::kOffsetDrift},
           {&M::kNoSample, flag::kNoSample},             {&M::kPitchLimit, flag::kPitchLimit},
           {&M::kAccelGate, flag::kAccelGate},           {&M::kTurnGate, flag::kTurnGate},
           {&M::kHoldOff, flag::kHoldOff},               {&M::kMagDisturbance, flag::kMagDisturbance},
           {&M::kBlackout, flag::kBlackout},             {&M::kCaution, flag::kCaution},
           {&M::kUncalibrated, flag::kUncalibrated},     {&M::kModelExpired, flag::kModelExpired},
           {&M::kNoPosition, flag::kNoPosition}}};
}
// Flags 27-30: the AHRS heading mode.
template <class M>
constexpr std::array<FlagSignal, 4> ahrs_flag_signals() {
  return {{{&M::kAhrs, flag::kAhrs},
           {&M::kHeadingFree, flag::kHeadingFree},
           {&M::kFreeLimit, flag::kFreeLimit},
           {&M::kAhrsAligning, flag::kAhrsAligning}}};
}
template <std::size_t A, std::size_t B>
constexpr std::array<FlagSignal, A + B> joined(const std::array<FlagSignal, A>& a, const std::array<FlagSignal, B>& b) {
  std::array<FlagSignal, A + B> out{};
  for (std::size_t i = 0; i < A; ++i) out[i] = a[i];
  for (std::size_t i = 0; i < B; ++i) out[A + i] = b[i];
  return out;
}
// CANaerospace's ULONG carries every flag as bit n.
constexpr auto kCasFlagSignals =
    joined(joined(compass_flag_signals<cas::StrapdownStatusFlags>(),
                  std::array<FlagSignal, 4>{{{&cas::StrapdownStatusFlags::kGyroSaturated, flag::kGyroSaturated},
                                             {&cas::StrapdownStatusFlags::kGyroNotFinite, flag::kGyroNotFinite},
                                             {&cas::StrapdownStatusFlags::kGyroStuck, flag::kGyroStuck},
                                             {&cas::StrapdownStatusFlags::kGyroOutOfRange, flag::kGyroOutOfRange}}}),
           ahrs_flag_signals<cas::StrapdownStatusFlags>());
static_assert(kCasFlagSignals.size() == kFlagNames.size(), "every flag has a CANaerospace status bit");

// The counters and condition bits of the status frames.
struct CounterSignals {
  const can::SignalSpec *tx_drops, *rx_errors, *bus_off, *overrun, *queue_overflow, *heading_valid, *attitude_valid,
      *true_heading_valid;
};
template <class M>
constexpr CounterSignals counter_signals() {
  return {&M::kCanTxDropCount, &M::kCanRxErrorCount, &M::kCanBusOffCount,  &M::kOverrunActive,
          &M::kQueueOverflowActive, &M::kHeadingValid, &M::kAttitudeValid, &M::kTrueHeadingValid};
}
constexpr CounterSignals kCasCounterSignals = counter_signals<cas::StrapdownStatusCounters>();

// The longest outage in whole ms, saturating (a UDINT holds 49 days).
std::uint32_t longest_outage_ms(const NodeStatus& status) {
  const std::int64_t ms = status.longest_outage_ns / 1000000;
  return ms <= 0 ? 0u : ms >= 0xFFFFFFFFll ? 0xFFFFFFFFu : static_cast<std::uint32_t>(ms);
}

double value_of(Quantity q, const AttitudeSolution& s, can::Profile profile) {
  switch (q) {
    case Quantity::kAccLongitudinal_g: return s.acc_g.x();
    case Quantity::kAccLateral_g: return s.acc_g.y();
    case Quantity::kAccNormal_g: return -s.acc_g.z();  // body z is down; the bus wants up +
    case Quantity::kPitch_deg: return s.pitch_deg;
    case Quantity::kRoll_deg: return wrap_180(s.roll_deg);
    case Quantity::kHeading180_deg: return wrap_180(s.heading_mag_deg);
    case Quantity::kHeadingRate_deg_s: return s.heading_rate_deg_s;
    // Body FRD: p about x (right wing down +), q about y (nose up +), r about z (nose right +).
    case Quantity::kRollRate_deg_s: return s.gyro_dps.x() - s.gyro_bias_dps.x();
    case Quantity::kPitchRate_deg_s: return s.gyro_dps.y() - s.gyro_bias_dps.y();
    case Quantity::kYawRate_deg_s: return s.gyro_dps.z() - s.gyro_bias_dps.z();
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

void put(const can::SignalSpec* signal, double value, CanFrame& frame) {
  can::encode_signal(signal->layout, value, frame.data.data(), frame.dlc);
}

void put_flags(std::span<const FlagSignal> signals, FlagWord flags, CanFrame& frame) {
  for (const FlagSignal& f : signals) put(f.signal, (flags & f.bit) != 0 ? 1 : 0, frame);
}

}  // namespace

std::span<const PublishedFrame> published_frames(can::Profile profile) {
  if (profile == can::Profile::kCanfix) return kCanfixFrames;
  return kCanaerospaceFrames;
}

std::uint8_t wire_dlc(const PublishedFrame& frame) {
  if (frame.message != &fix::NodeSpecific::kFrame) return frame.message->dlc;
  return frame.quantity == Quantity::kStatusFlags ? 5 : 7;
}

can::BusLoad published_bus_load(can::Profile profile, TimeNs tick_ns, bool gyro_fitted) {
  can::BusLoad load;
  const double tick_Hz = 1e9 / static_cast<double>(tick_ns > 0 ? tick_ns : 1);
  for (const PublishedFrame& f : published_frames(profile)) {
    if (f.message->cycle_ms == 0) continue;
    if (needs_gyro(f.quantity) && !gyro_fitted) continue;  // as the constructor: no gyro, no rates
    const double rate = std::min(1000.0 / f.message->cycle_ms, tick_Hz);
    load.frames_per_s += rate;
    load.bits_per_s_nominal += rate * can::frame_bits_nominal(wire_dlc(f));
    load.bits_per_s_worst += rate * can::frame_bits_worst(wire_dlc(f));
  }
  return load;
}

CanPublisher::CanPublisher(can::Profile profile, std::uint8_t node_id, CanPort& port, ClockPort& clock, TimeNs tick_ns,
                           bool gyro_fitted)
    : profile_(profile), node_id_(node_id), port_(port), clock_(clock), tick_ns_(tick_ns > 0 ? tick_ns : 1) {
  for (const PublishedFrame& f : published_frames(profile)) {
    if (f.message->cycle_ms == 0 || count_ == kMaxMessages) continue;
    if (needs_gyro(f.quantity) && !gyro_fitted) continue;  // no gyro: no body-rate frames at all
    Slot& slot = slots_[count_++];
    slot.frame = &f;
    slot.id = f.message->id;
    if (profile == can::Profile::kCanfix && f.message == &fix::NodeSpecific::kFrame) {
      slot.id = can::kCanfixNodeSpecificBase + node_id;  // node-specific: 1760 + our node ID
    }
    slot.interval_ns = static_cast<TimeNs>(f.message->cycle_ms) * kNsPerMs;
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

bool CanPublisher::set_parameter_enabled(std::uint32_t parameter_id, bool enabled) {
  for (std::size_t i = 0; i < count_; ++i) {
    Slot& slot = slots_[i];
    if (slot.id != parameter_id || slot.frame->value == nullptr) continue;  // parameters only, not status
    slot.enabled = enabled;
    return true;
  }
  return false;
}

bool CanPublisher::parameter_enabled(std::uint32_t parameter_id) const {
  for (std::size_t i = 0; i < count_; ++i) {
    if (slots_[i].id == parameter_id && slots_[i].frame->value != nullptr) return slots_[i].enabled;
  }
  return false;
}

void CanPublisher::report_all() {
  if (!started_) return;  // the first publish() sends everything anyway
  const TimeNs now_ns = clock_.now_ns();
  for (std::size_t i = 0; i < count_; ++i) {
    Slot& slot = slots_[i];
    if (slot.frame->value != nullptr && slot.enabled) slot.next_due_ns = now_ns;
  }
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
    if (!slot.enabled) {  // disabled (CAN-FIX): keeps its schedule, sends nothing
      slot.next_due_ns += slot.interval_ns;
      if (slot.next_due_ns <= now_ns) slot.next_due_ns = now_ns + slot.interval_ns;
      continue;
    }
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
  const PublishedFrame& f = *slot.frame;
  frame.dlc = wire_dlc(f);
  const CanPortCounters port = port_.counters();
  const std::uint32_t tx_drops = port.tx_drop_full + port.tx_error;
  const std::uint32_t rx_errors = port.rx_error_frames + port.rx_overflow_drops + counters_.rx_malformed_count;
  auto put_counters = [&](const CounterSignals& c) {
    put(c.tx_drops, tx_drops & 0xFFu, frame);
    put(c.rx_errors, rx_errors & 0xFFu, frame);
    put(c.bus_off, port.bus_off & 0xFFu, frame);
    put(c.overrun, status.overrun ? 1 : 0, frame);
    put(c.queue_overflow, status.queue_overflow ? 1 : 0, frame);
    put(c.heading_valid, s.heading_valid ? 1 : 0, frame);
    put(c.attitude_valid, s.attitude_valid ? 1 : 0, frame);
    put(c.true_heading_valid, s.heading_true_valid ? 1 : 0, frame);
  };

  if (profile_ == can::Profile::kCanaerospace) {
    // Bytes 0-3 of every frame: node ID, data type, service code, message code.
    put(f.node_id, node_id_, frame);
    put(f.message_code, slot.message_code, frame);
    if (f.quantity == Quantity::kStatusFlags) {
      put(f.data_type, can::data_type::kUlong, frame);
      put_flags(kCasFlagSignals, s.flags, frame);
    } else if (f.quantity == Quantity::kStatusCounters) {
      put(f.data_type, can::data_type::kUchar4, frame);
      put_counters(kCasCounterSignals);
    } else if (f.quantity == Quantity::kStatusOutages) {
      put(f.data_type, can::data_type::kUshort2, frame);
      put(&cas::StrapdownOutages::kOutageCount, status.outage_count & 0xFFFFu, frame);
      put(&cas::StrapdownOutages::kLongestOutage, std::min<std::uint32_t>(longest_outage_ms(status), 0xFFFFu), frame);
    } else {
      const double value = value_of(f.quantity, s, profile_);
      DataStatus code = status_for(f.quantity, s);
      if (code == DataStatus::kGood && !std::isfinite(value)) code = DataStatus::kInvalid;
      put(f.data_type, can::data_type::kFloat, frame);
      put(f.service_code, static_cast<double>(code), frame);
      put(f.value, value, frame);
    }
    return;
  }

  // CAN-FIX node status: one parameter per message, its type in bytes 1-2.
  if (f.message == &NodeSpecific::kFrame) {
    put(&NodeSpecific::kControlCode, kControlCodeNodeStatus, frame);
    if (f.quantity == Quantity::kStatusFlags) {  // WORD
      put(&NodeSpecific::kStatusType, kStatusTypeWord, frame);
      put_flags(kFixStatusWordFlags, s.flags, frame);
      put(&NodeSpecific::kStatusUncalibrated, (s.flags & flag::kUncalibrated) != 0 ? 1 : 0, frame);
      put(&NodeSpecific::kStatusTimingFault, status.overrun || status.queue_overflow ? 1 : 0, frame);
      put(&NodeSpecific::kStatusHeadingCondition, (s.flags & kHeadingConditions) != 0 ? 1 : 0, frame);
      return;
    }
    std::uint16_t type = kStatusTypeRxOverruns;
    std::uint32_t count = port.rx_overflow_drops;
    switch (f.quantity) {
      case Quantity::kStatusTxErrors: type = kStatusTypeTxErrors, count = tx_drops; break;
      case Quantity::kStatusRxErrors: type = kStatusTypeRxErrors, count = port.rx_error_frames + counters_.rx_malformed_count; break;
      case Quantity::kStatusFlagWord: type = kStatusTypeFlagWord, count = static_cast<std::uint32_t>(s.flags); break;
      case Quantity::kStatusOutages: type = kStatusTypeOutages, count = status.outage_count; break;
      case Quantity::kStatusLongestOutage: type = kStatusTypeLongestOutage, count = longest_outage_ms(status); break;
      default: break;
    }
    put(&NodeSpecific::kStatusType, type, frame);
    put(&NodeSpecific::kStatusCounter, count, frame);
    return;
  }
  const double value = value_of(f.quantity, s, profile_);
  DataStatus code = status_for(f.quantity, s);
  if (code == DataStatus::kGood && !std::isfinite(value)) code = DataStatus::kInvalid;
  const CanfixStatusBits bits = canfix_bits(code);
  put(f.node_id, node_id_, frame);
  put(f.index, 0, frame);  // index 0
  put(f.quality, bits.quality ? 1 : 0, frame);
  put(f.failure, bits.failure ? 1 : 0, frame);
  put(f.value, value, frame);
}

}  // namespace strapdown
