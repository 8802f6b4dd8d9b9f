// can_node_services: the CANaerospace node services on channel 0 (request ID 128, response 129).
//
//   IDS (service 0, identification): answered for requests addressed to our node ID or to 0
//       (all nodes), in the frame after the request arrives (<= one 10 ms frame at 100 Hz, well
//       inside the 100 ms the spec allows). Response: UCHAR4 [hardware rev, software rev,
//       ID distribution 0, header type 0], message code = the request's.
//   TIS (service 5, transmission interval): SHORT2 [CAN-ID, interval ms] changes one published
//       ID's interval. Response NODATA, message code 0 = applied, 255 = rejected (an ID we do
//       not publish, or an interval outside [frame period, 32767 ms]); rejected changes nothing.
//
// Anything else changes no state: a frame shorter than the 4-byte header, an IDS request whose
// data type is not NODATA, a TIS request that is not DLC 8 SHORT2, or an unknown service
// addressed to us is counted as malformed (and reaches the status frame's RX error count);
// requests for other nodes are ignored; frames on IDs we do not consume are counted apart.
// At most kMaxFramesPerRun frames are handled per minor frame, so a flood cannot starve the
// loop: the rest waits in the socket queue, whose overflow the port counts.
//
// Frames on IDs other than 128 go to the data consumers (can_position_input); unknown service
// codes to the extensions (can_calibration_service), which answer even bad requests with an
// error code (counted as malformed too). The CAN-FIX profile has no CANaerospace node services:
// there service requests are counted as ignored.
#pragma once

#include <array>
#include <cstdint>

#include "libraries/can_codec/can_codec.hpp"
#include "interfaces/can_consumers.hpp"
#include "interfaces/can_port.hpp"
#include "interfaces/runnable.hpp"

namespace strapdown {

struct NodeIdentity {
  std::uint8_t hardware_revision = 1;
  std::uint8_t software_revision = 1;
};

class CanNodeServices final : public Runnable {
 public:
  static constexpr int kMaxFramesPerRun = 64;
  static constexpr std::uint8_t kServiceIds = 0;
  static constexpr std::uint8_t kServiceTis = 5;
  static constexpr std::uint8_t kTisRejected = 255;

  static constexpr std::size_t kMaxConsumers = 4;

  CanNodeServices(CanPort& port, CanTransmitControl& publisher, NodeIdentity identity = {});
  // Start-up only. Frames on other IDs go to the consumers in turn (GPS position input);
  // service codes this class does not know go to the extensions (calibration services 100-104).
  bool add_consumer(CanDataConsumer& consumer);
  bool add_extension(NodeServiceExtension& extension);
  void run(const FrameContext& frame) override;
  // One received frame (run() calls this for each; tests call it directly).
  void handle(const CanFrame& frame);

  struct Counters {
    std::uint32_t ids_answered = 0;
    std::uint32_t tis_applied = 0;
    std::uint32_t tis_rejected = 0;
    std::uint32_t malformed = 0;       // bad requests addressed to us (also in the status frame)
    std::uint32_t other_node = 0;      // requests for another node
    std::uint32_t ignored = 0;         // frames on IDs nobody consumes
    std::uint32_t response_drops = 0;  // answers the port could not send
  };
  const Counters& counters() const { return counters_; }

 private:
  void respond(const CanFrame& response);
  void reject_malformed();

  CanPort& port_;
  CanTransmitControl& publisher_;
  std::array<CanDataConsumer*, kMaxConsumers> consumers_{};
  std::size_t consumer_count_ = 0;
  std::array<NodeServiceExtension*, kMaxConsumers> extensions_{};
  std::size_t extension_count_ = 0;
  NodeIdentity identity_;
  Counters counters_{};
};

}  // namespace strapdown
