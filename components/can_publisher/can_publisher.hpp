// can_publisher: turns the newest solution and node status into the profile's DBC frames, each
// at its own interval (GenMsgCycleTime by default, changed at run time by TIS, service 5).
//
// Called by output_publisher every frame (divisor 1): it keeps a due time per CAN ID on the
// schedule clock, so intervals need not be multiples of the frame period (a 12.5 ms ID alternates
// 10 and 20 ms at 100 Hz and averages 12.5). Start times are staggered one tick apart so the IDs
// do not all hit a 10-frame TX queue in the same frame. Everything is in place at construction;
// publish() allocates nothing.
//
// Data status (why a value is invalid) goes into every frame: the CANaerospace service code
// (0 = good, DataStatus otherwise) or the CAN-FIX quality/failure bits. The CANaerospace message
// code counts per ID and wraps 255 -> 0; it advances for frames the port had to drop too, so a
// receiver sees the loss as a gap.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "libraries/can_frames/can_frames.hpp"
#include "interfaces/can_consumers.hpp"
#include "interfaces/can_port.hpp"
#include "interfaces/clock_port.hpp"
#include "interfaces/solution_sink_port.hpp"

namespace strapdown {

// What a published frame carries (how the publisher fills it).
enum class Quantity : std::uint8_t {
  kAccLongitudinal_g, kAccLateral_g, kAccNormal_g,
  kPitch_deg, kRoll_deg,
  kHeading180_deg, kHeadingRate_deg_s, kHeadingMag_deg, kDeclination_deg, kHeadingTrue180_deg,
  kPitchRate_deg_s, kRollRate_deg_s, kYawRate_deg_s,  // body rates (gyro fitted only)
  kStatusFlags, kStatusCounters,  // CANaerospace 1800 / 1801; CAN-FIX node status type 0 (the word)
  kStatusTxErrors, kStatusRxErrors, kStatusRxOverruns,  // CAN-FIX node status types 5, 6, 7
  kStatusFlagWord,  // CAN-FIX node status type 256 (device defined): every pipeline flag, UDINT
  kStatusOutages,        // CANaerospace 1802 (count and longest); CAN-FIX node status type 257 (count)
  kStatusLongestOutage,  // CAN-FIX node status type 258 (device defined): the longest outage, ms
};

// One periodic frame of a profile: its DBC message, what it carries, and the signals the
// publisher fills, all by generated name (libraries/can_frames). Null: the frame has no such
// signal. CANaerospace frames use node_id..message_code; CAN-FIX frames node_id, index,
// quality, failure (status: node_id is the control code).
struct PublishedFrame {
  const can::MessageSpec* message = nullptr;
  Quantity quantity = Quantity::kStatusFlags;
  const can::SignalSpec* value = nullptr;
  const can::SignalSpec* node_id = nullptr;
  const can::SignalSpec* data_type = nullptr;
  const can::SignalSpec* service_code = nullptr;
  const can::SignalSpec* message_code = nullptr;
  const can::SignalSpec* index = nullptr;
  const can::SignalSpec* quality = nullptr;
  const can::SignalSpec* failure = nullptr;
};
// The periodic frames of a profile, in DBC order (tests/can_publisher checks that every periodic
// message the DBC says the node sends is here).
std::span<const PublishedFrame> published_frames(can::Profile profile);
// The DLC a published frame has on the wire: its message's, except CAN-FIX node status (code and
// type, then the parameter: WORD for the status word, DLC 5; UDINT for the others, DLC 7).
std::uint8_t wire_dlc(const PublishedFrame& frame);
// The load of a node's own periodic frames at their default intervals (GenMsgCycleTime), with
// publish() called every tick_ns: an interval shorter than the tick goes out once a tick. The
// figure `strapdown run` holds against can.max_bus_share_pct at can.bitrate_bps.
can::BusLoad published_bus_load(can::Profile profile, TimeNs tick_ns, bool gyro_fitted = false);

// CANaerospace service code of a data frame (dbc VAL_ tables): why the value is not good.
enum class DataStatus : std::uint8_t {
  kGood = 0,
  kSensorFault = 1,      // magnetometer/accelerometer fault flags
  kNoSample = 2,         // no new sensor sample
  kPitchLimit = 3,       // |pitch| near 90 deg: heading undefined
  kMagDisturbance = 4,   // field strength or dip disagrees with the model
  kBlackout = 5,         // horizontal field too weak for a heading
  kAccelOrTurn = 6,      // acceleration / turn gate or its hold-off
  kNoPosition = 7,       // no position: no declination, no true heading
  kModelExpired = 8,     // geomagnetic model outside its validity window
  kInvalid = 9,          // invalid for another reason (or the value is not finite)
};

DataStatus attitude_status(const AttitudeSolution& s);
DataStatus acceleration_status(const AttitudeSolution& s);
DataStatus heading_status(const AttitudeSolution& s);
DataStatus true_heading_status(const AttitudeSolution& s);
DataStatus variation_status(const AttitudeSolution& s);
DataStatus body_rate_status(const AttitudeSolution& s);
DataStatus status_for(Quantity quantity, const AttitudeSolution& s);
// The body-rate frames exist only on a node with a rate gyro.
bool needs_gyro(Quantity quantity);
// CAN-FIX function byte bits: quality (bit 1, data may be bad) or failure (bit 2, known bad).
struct CanfixStatusBits {
  bool quality = false;
  bool failure = false;
};
CanfixStatusBits canfix_bits(DataStatus status);

class CanPublisher final : public SolutionSinkPort, public CanTransmitControl {
 public:
  static constexpr std::size_t kMaxMessages = 24;  // every published frame of either profile (static_assert)

  // tick_ns: how often publish() is called (frame period x output divisor).
  // gyro_fitted: the body-rate frames (CANaerospace 303-305, CAN-FIX 1024-1026) are published.
  CanPublisher(can::Profile profile, std::uint8_t node_id, CanPort& port, ClockPort& clock, TimeNs tick_ns,
               bool gyro_fitted = false);

  void publish(const AttitudeSolution& solution, const NodeStatus& status) override;

  // TIS: false (nothing changed) for an ID we do not publish or an interval outside
  // [tick, 32767 ms].
  bool set_interval_ms(std::uint32_t can_id, std::int32_t interval_ms) override;
  std::optional<std::uint32_t> interval_ms(std::uint32_t can_id) const;
  // CAN-FIX disable / enable parameter (control codes 3, 4): false for an ID that is not one of
  // our parameters (the spec's "unknown parameter"). A disabled parameter is not sent, not even
  // by a node report.
  bool set_parameter_enabled(std::uint32_t parameter_id, bool enabled) override;
  bool parameter_enabled(std::uint32_t parameter_id) const;
  // CAN-FIX node report (control code 5): every enabled parameter goes out at the next publish().
  void report_all() override;
  // The periodic IDs this node publishes, in table order.
  std::size_t message_count() const { return count_; }
  std::uint32_t message_id(std::size_t i) const { return slots_[i].id; }

  // Malformed frames on consumed IDs (node services) reach the status frame through here.
  void count_rx_malformed() override { ++counters_.rx_malformed_count; }
  struct Counters {
    std::uint32_t sent_count = 0;
    std::uint32_t dropped_count = 0;       // kDroppedFull or kError
    std::uint32_t rx_malformed_count = 0;  // reported by the node services
  };
  const Counters& counters() const { return counters_; }

  can::Profile profile() const { return profile_; }
  std::uint8_t node_id() const override { return node_id_; }
  bool canfix() const override { return profile_ == can::Profile::kCanfix; }

 private:
  struct Slot {
    const PublishedFrame* frame = nullptr;
    std::uint32_t id = 0;
    TimeNs interval_ns = 0;
    TimeNs next_due_ns = 0;
    TimeNs last_sent_ns = 0;
    std::uint8_t message_code = 0;
    bool sent_once = false;
    bool enabled = true;
  };
  void build(const Slot& slot, const AttitudeSolution& s, const NodeStatus& status, CanFrame& frame) const;

  can::Profile profile_;
  std::uint8_t node_id_;
  CanPort& port_;
  ClockPort& clock_;
  TimeNs tick_ns_;
  std::array<Slot, kMaxMessages> slots_{};
  std::size_t count_ = 0;
  bool started_ = false;
  Counters counters_{};
};

}  // namespace strapdown
