// can_node_services: the node services of both profiles, answered within one minor frame of the
// request (<= 10 ms at 100 Hz; CANaerospace allows 100 ms). Layouts: dbc/*.dbc, by generated name.
//
// CANaerospace V1.7, channel 0 (request ID 128, response 129):
//   IDS (service 0, identification): answered for requests addressed to our node ID or to 0
//       (all nodes). Response: UCHAR4 [hardware rev, software rev, ID distribution 0, header
//       type 0], message code = the request's.
//   TIS (service 5, transmission interval): SHORT2 [CAN-ID, interval ms] changes one published
//       ID's interval. Response NODATA, message code 0 = OK, -6 (0xFA) = CAN identifier or
//       transmission rate out of range (an ID we do not publish, or an interval outside
//       [frame period, 32767 ms]); a refused change changes nothing.
//   Anything else changes no state: a frame shorter than the 4-byte header, an IDS request whose
//   data type is not NODATA, a TIS request that is not DLC 8 SHORT2, or an unknown service
//   addressed to us is counted as malformed (and reaches the status frame's RX error count);
//   requests for other nodes are ignored. Unknown service codes go to the extensions first
//   (can_calibration_service, 100-106), which answer even bad requests with their own code.
//
// CAN-FIX (node-specific messages, received on 1760 + the sender's node ID, answered on 1760 +
// ours; byte 1 of a response = the requesting node). The mandatory ones:
//   0 node identification (DLC 2; broadcast too): [0, requester, 1 (spec), device type 0x31
//       AHRS, firmware revision, model number 24 bits LE], DLC 8.
//   1 bit rate set (broadcast too): refused (the bit rate is the interface's, set by the
//       system), answered [1, requester, 0xFF] as the spec says for a failure.
//   2 node ID set (addressed only): refused; the spec's failure answer is no answer.
//   3 disable / 4 enable parameter (4: addressed only): [cc, requester, 0 = done | 1 = unknown
//       parameter]; a disabled parameter is not sent until enabled (not kept over a restart).
//   5 node report (broadcast too): every enabled parameter goes out at the next publish; no
//       answer.
//   Frames that are responses of other nodes (by DLC and content), other control codes and
//   requests for other nodes are ignored.
// Frames on other IDs go to the data consumers (can_position_input). At most kMaxFramesPerRun
// frames are handled per minor frame, so a flood cannot starve the loop: the rest waits in the
// socket queue, whose overflow the port counts.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "libraries/can_frames/can_frames.hpp"
#include "interfaces/can_consumers.hpp"
#include "interfaces/can_port.hpp"
#include "interfaces/runnable.hpp"

namespace strapdown {

struct NodeIdentity {
  std::uint8_t hardware_revision = 1;
  std::uint8_t software_revision = 1;    // CAN-FIX: the firmware revision
  std::uint8_t canfix_device_type = 0x31;  // CAN-FIX suggested device type: AHRS
  std::uint32_t model_number = 1;        // CAN-FIX identification, 24 bits
};

class CanNodeServices final : public Runnable {
 public:
  static constexpr int kMaxFramesPerRun = 64;
  static constexpr std::uint8_t kServiceIds = can::cas::NodeServiceRequest::ServiceCodeValues::kIdsIdentification;
  static constexpr std::uint8_t kServiceTis = can::cas::NodeServiceRequest::ServiceCodeValues::kTisTransmissionInterval;
  static constexpr std::uint8_t kTisOutOfRange = 0xFA;  // -6: the spec's "out of range"

  static constexpr std::size_t kMaxConsumers = 4;

  CanNodeServices(CanPort& port, CanTransmitControl& publisher, NodeIdentity identity = {});
  // Start-up only. Frames on other IDs go to the consumers in turn (GPS position input);
  // service codes this class does not know go to the extensions (calibration and compass swing services 100-106).
  bool add_consumer(CanDataConsumer& consumer);
  bool add_extension(NodeServiceExtension& extension);
  void run(const FrameContext& frame) override;
  // One received frame (run() calls this for each; tests call it directly).
  void handle(const CanFrame& frame);

  // The CAN IDs the node services take from the bus for a profile: CANaerospace channel 0's
  // request ID; CAN-FIX every other node's node-specific channel (1761-2015).
  static std::span<const std::uint32_t> requests_consumed(can::Profile profile);
  static constexpr std::size_t kCanfixRequestIdCount = 255;  // 1760 + node ID 1-255

  struct Counters {
    std::uint32_t ids_answered = 0;
    std::uint32_t tis_applied = 0;
    std::uint32_t tis_rejected = 0;
    std::uint32_t malformed = 0;       // bad requests addressed to us (also in the status frame)
    std::uint32_t other_node = 0;      // requests for another node
    std::uint32_t ignored = 0;         // frames on IDs nobody consumes
    std::uint32_t response_drops = 0;  // answers the port could not send
    // CAN-FIX node-specific requests addressed to us: answered (identification, disable/enable),
    // refused (bit rate, node ID set, unknown parameter), node reports.
    std::uint32_t canfix_answered = 0;
    std::uint32_t canfix_refused = 0;
    std::uint32_t canfix_reports = 0;
  };
  const Counters& counters() const { return counters_; }

 private:
  void respond(const CanFrame& response);
  void handle_canaerospace(const CanFrame& frame);
  void handle_canfix(const CanFrame& frame);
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
