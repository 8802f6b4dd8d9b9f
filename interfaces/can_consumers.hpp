// The seams around the node services (components/can_node_services owns the one receive loop
// of the CAN port): the parts that consume frames from it, and what it controls in the publisher.
#pragma once

#include <cstdint>

#include "interfaces/can_port.hpp"

namespace strapdown {

// Normal-operation data from other nodes (GPS position, UTC). consume() returns false for an ID
// it does not take (the frame goes to the next consumer); bad frames are counted inside.
class CanDataConsumer {
 public:
  virtual ~CanDataConsumer() = default;
  virtual bool consume(const CanFrame& frame) = 0;
};

// User-defined node services (codes 100-255) on the service channel. The node services have
// checked the header (DLC >= 4, addressed to us or to all). handle_service() returns false for
// a service code it does not offer; otherwise it fills `response` (dlc 0: no answer), sets
// `malformed` when the request was (the node services count it), and returns true.
class NodeServiceExtension {
 public:
  virtual ~NodeServiceExtension() = default;
  virtual bool handle_service(const CanFrame& request, CanFrame& response, bool& malformed) = 0;
};

// What the node services need of the frame publisher (components/can_publisher), so neither
// includes the other: who the node is on the bus, TIS (service 5: one published ID's interval),
// CAN-FIX parameter enable/disable and node report, and the count of malformed received frames
// that the status frame reports.
class CanTransmitControl {
 public:
  virtual ~CanTransmitControl() = default;
  virtual std::uint8_t node_id() const = 0;
  // Which node services answer: CANaerospace's (channel 0) or CAN-FIX's (node-specific messages).
  virtual bool canfix() const = 0;
  // CANaerospace TIS: false (nothing changed) for an ID not published or an interval it cannot
  // honour.
  virtual bool set_interval_ms(std::uint32_t can_id, std::int32_t interval_ms) = 0;
  // CAN-FIX disable / enable parameter: false for an ID that is not one of our parameters.
  virtual bool set_parameter_enabled(std::uint32_t parameter_id, bool enabled) = 0;
  // CAN-FIX node report: every enabled parameter goes out at the next publish.
  virtual void report_all() = 0;
  virtual void count_rx_malformed() = 0;
};

}  // namespace strapdown
