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

std::span<const std::uint32_t> CanNodeServices::requests_consumed(can::Profile profile) {
  static constexpr std::array<std::uint32_t, 1> kCanaerospace{can::kServiceRequestId};
  static constexpr auto kCanfix = [] {
    std::array<std::uint32_t, kCanfixRequestIdCount> ids{};
    for (std::uint32_t n = 1; n <= kCanfixRequestIdCount; ++n) ids[n - 1] = can::kCanfixNodeSpecificBase + n;
    return ids;
  }();
  if (profile == can::Profile::kCanfix) return kCanfix;
  return kCanaerospace;
}

void CanNodeServices::handle(const CanFrame& frame) {
  const bool canfix = publisher_.canfix();
  if (canfix && frame.id > can::kCanfixNodeSpecificBase && frame.id <= can::kCanfixNodeSpecificBase + 255) {
    handle_canfix(frame);
    return;
  }
  if (!canfix && frame.id == can::kServiceRequestId) {
    handle_canaerospace(frame);
    return;
  }
  for (std::size_t i = 0; i < consumer_count_; ++i) {
    if (consumers_[i]->consume(frame)) return;
  }
  ++counters_.ignored;
}

void CanNodeServices::handle_canfix(const CanFrame& frame) {
  using Request = can::fix::NodeSpecificRequest;
  using Response = can::fix::NodeSpecific;
  using Code = Request::ControlCodeValues;
  const std::uint32_t requester = frame.id - can::kCanfixNodeSpecificBase;
  if (requester == publisher_.node_id() || frame.dlc < 2) {  // our own channel, or no destination
    ++counters_.ignored;
    return;
  }
  const int code = get(Request::kControlCode, frame);
  const int destination = get(Request::kDestination, frame);
  const bool broadcast = destination == 0;
  if (!broadcast && destination != publisher_.node_id()) {
    ++counters_.other_node;
    return;
  }
  // Requests have one length each; a frame of another length on this control code is another
  // node's response (or malformed) and is not for us to answer.
  const int request_dlc = code == Code::kNodeIdentification || code == Code::kNodeReport ? 2
                          : code == Code::kBitRateSet || code == Code::kNodeIdSet       ? 3
                          : code == Code::kDisableParameter || code == Code::kEnableParameter ? 4
                                                                                               : -1;
  const bool broadcast_allowed = code != Code::kNodeIdSet && code != Code::kEnableParameter;  // the spec's table
  if (request_dlc < 0 || frame.dlc != request_dlc || (broadcast && !broadcast_allowed)) {
    ++counters_.ignored;
    return;
  }
  CanFrame response;
  response.id = can::kCanfixNodeSpecificBase + publisher_.node_id();
  response.dlc = 3;
  put(Response::kControlCode, code, response);
  if (code == Code::kNodeIdentification) {
    response.dlc = Response::kFrameDlc;
    put(Response::kIdsDestination, requester, response);
    put(Response::kIdsSpecification, 1, response);
    put(Response::kIdsDeviceType, identity_.canfix_device_type, response);
    put(Response::kIdsFirmwareRevision, identity_.software_revision, response);
    put(Response::kIdsModelNumber, identity_.model_number & 0xFFFFFFu, response);
    ++counters_.canfix_answered;
    respond(response);
  } else if (code == Code::kBitRateSet) {
    if (get(Request::kBitRateCode, frame) == 0xFF) {  // another node's failure response
      ++counters_.ignored;
      return;
    }
    put(Response::kBitRateDestination, requester, response);
    put(Response::kBitRateResult, 0xFF, response);
    ++counters_.canfix_refused;
    respond(response);
  } else if (code == Code::kNodeIdSet) {
    if (get(Request::kNewNodeId, frame) == 0) {  // another node's success response
      ++counters_.ignored;
      return;
    }
    ++counters_.canfix_refused;  // no answer: the spec's way to say it failed
  } else if (code == Code::kDisableParameter || code == Code::kEnableParameter) {
    const bool enable = code == Code::kEnableParameter;
    const int parameter = get(enable ? Request::kEnableParameterId : Request::kDisableParameterId, frame);
    const bool known = publisher_.set_parameter_enabled(static_cast<std::uint32_t>(parameter), enable);
    // A broadcast disable of a parameter we do not send is not ours to answer.
    if (!known && broadcast) return;
    put(enable ? Response::kEnableDestination : Response::kDisableDestination, requester, response);
    put(enable ? Response::kEnableResult : Response::kDisableResult, known ? 0 : 1, response);
    if (known) {
      ++counters_.canfix_answered;
    } else {
      ++counters_.canfix_refused;
    }
    respond(response);
  } else if (code == Code::kNodeReport) {
    publisher_.report_all();
    ++counters_.canfix_reports;
  }
}

void CanNodeServices::handle_canaerospace(const CanFrame& frame) {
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
    put(Response::kMessageCode, ok ? 0 : kTisOutOfRange, response);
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
