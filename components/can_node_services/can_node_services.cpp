#include "components/can_node_services/can_node_services.hpp"

namespace strapdown {
namespace {
using Request = can::cas::NodeServiceRequest;
using Response = can::cas::NodeServiceResponse;

int get(const can::SignalSpec& signal, const CanFrame& f) {
  return static_cast<int>(can::decode_signal(signal.layout, f.data.data(), f.dlc).value_or(-1));
}
void put(const can::SignalSpec& signal, double value, CanFrame& f) {
  can::encode_signal(signal.layout, value, f.data.data(), f.dlc);
}
}  // namespace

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
  const int node = get(Request::kNodeId, frame);
  const int type = get(Request::kDataType, frame);
  const int service = get(Request::kServiceCode, frame);
  const int message_code = get(Request::kMessageCode, frame);
  if (node != 0 && node != publisher_.node_id()) {
    ++counters_.other_node;
    return;
  }
  CanFrame response;
  response.id = can::kServiceResponseId;
  if (service == kServiceIds) {
    if (type != can::data_type::kNoData) {
      reject_malformed();
      return;
    }
    response.dlc = Response::kFrameDlc;
    put(Response::kNodeId, publisher_.node_id(), response);
    put(Response::kDataType, can::data_type::kUchar4, response);
    put(Response::kServiceCode, service, response);
    put(Response::kMessageCode, message_code, response);
    put(Response::kIdsHardwareRevision, identity_.hardware_revision, response);
    put(Response::kIdsSoftwareRevision, identity_.software_revision, response);
    put(Response::kIdsIdDistribution, 0, response);  // standard
    put(Response::kIdsHeaderType, 0, response);      // standard
    ++counters_.ids_answered;
    respond(response);
    return;
  }
  if (service == kServiceTis) {
    if (frame.dlc != Request::kFrameDlc || type != can::data_type::kShort2) {
      reject_malformed();
      return;
    }
    const int can_id = get(Request::kTisCanId, frame);
    const int interval_ms = get(Request::kTisInterval, frame);
    const bool ok = publisher_.set_interval_ms(static_cast<std::uint32_t>(can_id), interval_ms);
    if (ok) {
      ++counters_.tis_applied;
    } else {
      ++counters_.tis_rejected;
    }
    response.dlc = 4;  // the header only: NODATA
    put(Response::kNodeId, publisher_.node_id(), response);
    put(Response::kDataType, can::data_type::kNoData, response);
    put(Response::kServiceCode, service, response);
    put(Response::kMessageCode, ok ? 0 : kTisRejected, response);
    respond(response);
    return;
  }
  // The extensions fill the response themselves; they find the header bytes set.
  response.data[0] = publisher_.node_id();
  response.data[2] = static_cast<std::uint8_t>(service);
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
