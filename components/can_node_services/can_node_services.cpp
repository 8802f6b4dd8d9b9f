#include "components/can_node_services/can_node_services.hpp"

namespace strapdown {

CanNodeServices::CanNodeServices(CanPort& port, CanTransmitControl& publisher, NodeIdentity identity)
    : port_(port), publisher_(publisher), identity_(identity) {}

bool CanNodeServices::add_consumer(CanDataConsumer& consumer) {
  if (consumer_count_ == consumers_.size()) return false;
  consumers_[consumer_count_++] = &consumer;
  return true;
}

bool CanNodeServices::add_extension(NodeServiceExtension& extension) {
  if (extension_count_ == extensions_.size()) return false;
  extensions_[extension_count_++] = &extension;
  return true;
}

void CanNodeServices::run(const FrameContext& /*frame*/) {
  CanFrame frame;
  for (int i = 0; i < kMaxFramesPerRun && port_.receive(frame); ++i) handle(frame);
}

void CanNodeServices::reject_malformed() {
  ++counters_.malformed;
  publisher_.count_rx_malformed();
}

void CanNodeServices::respond(const CanFrame& response) {
  if (port_.send(response) != CanSendResult::kOk) ++counters_.response_drops;
}

void CanNodeServices::handle(const CanFrame& frame) {
  if (frame.id != can::kServiceRequestId) {
    for (std::size_t i = 0; i < consumer_count_; ++i) {
      if (consumers_[i]->consume(frame)) return;
    }
    ++counters_.ignored;
    return;
  }
  if (!publisher_.offers_node_services()) {
    ++counters_.ignored;
    return;
  }
  if (frame.dlc < 4 || frame.dlc > 8) {
    reject_malformed();
    return;
  }
  const std::uint8_t node = frame.data[0];
  const std::uint8_t type = frame.data[1];
  const std::uint8_t service = frame.data[2];
  const std::uint8_t message_code = frame.data[3];
  if (node != 0 && node != publisher_.node_id()) {
    ++counters_.other_node;
    return;
  }
  CanFrame response;
  response.id = can::kServiceResponseId;
  response.data[0] = publisher_.node_id();
  response.data[2] = service;
  if (service == kServiceIds) {
    if (type != can::data_type::kNoData) {
      reject_malformed();
      return;
    }
    response.dlc = 8;
    response.data[1] = can::data_type::kUchar4;
    response.data[3] = message_code;
    response.data[4] = identity_.hardware_revision;
    response.data[5] = identity_.software_revision;
    response.data[6] = 0;  // ID distribution: standard
    response.data[7] = 0;  // header type: standard
    ++counters_.ids_answered;
    respond(response);
    return;
  }
  if (service == kServiceTis) {
    if (frame.dlc != 8 || type != can::data_type::kShort2) {
      reject_malformed();
      return;
    }
    // SHORT2: two big-endian signed 16-bit values.
    const auto can_id = static_cast<std::int16_t>((frame.data[4] << 8) | frame.data[5]);
    const auto interval_ms = static_cast<std::int16_t>((frame.data[6] << 8) | frame.data[7]);
    const bool ok = can_id >= 0 && publisher_.set_interval_ms(static_cast<std::uint32_t>(can_id), interval_ms);
    if (ok) {
      ++counters_.tis_applied;
    } else {
      ++counters_.tis_rejected;
    }
    response.dlc = 4;
    response.data[1] = can::data_type::kNoData;
    response.data[3] = ok ? 0 : kTisRejected;
    respond(response);
    return;
  }
  for (std::size_t i = 0; i < extension_count_; ++i) {
    bool malformed = false;
    if (!extensions_[i]->handle_service(frame, response, malformed)) continue;
    if (malformed) reject_malformed();
    if (response.dlc > 0) respond(response);
    return;
  }
  reject_malformed();  // a service this node does not offer
}

}  // namespace strapdown
