// What the node services hand received frames to (components/can_node_services owns the one
// receive loop of the CAN port; these are the parts that consume frames from it).
#pragma once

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

}  // namespace strapdown
