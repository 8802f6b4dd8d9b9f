// Fuzz target: the CAN receive path -- every frame the node consumes (node service requests:
// IDS, TIS, the calibration and swing services 100-106; GPS latitude/longitude/height; UTC; the
// true airspeed, CANaerospace 316 and CAN-FIX 397), for both profiles. Input: a sequence of 11-byte records (id lo, id hi, dlc, 8 data bytes).
// Invariants beyond "no crash":
//   - a calibration request answered with a non-zero result code never changes the state;
//   - a node that is not at rest never leaves idle, whatever it is sent;
//   - every published interval stays within [frame period, 32767 ms];
//   - the position, when valid, is finite and on the globe;
//   - the airspeed, when there is one, is finite and within 0-350 m/s;
//   - the CAN-FIX profile answers nothing.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "components/can_airspeed_input/can_airspeed_input.hpp"
#include "components/can_calibration_service/can_calibration_service.hpp"
#include "components/can_node_services/can_node_services.hpp"
#include "components/can_position_input/can_position_input.hpp"
#include "components/can_publisher/can_publisher.hpp"
#include "platform/sim/sim_clock.hpp"
#include "tests/fuzz/fuzz_check.hpp"
#include "tests/support/memory_can_port.hpp"

using namespace strapdown;

namespace {

// The IDs the node consumes, so most records hit a real decoder; other IDs still get through.
constexpr std::uint32_t kConsumed[] = {128, 316, 397, 1036, 1037, 1038, 1200};

struct Node {
  explicit Node(can::Profile profile, bool at_rest) : publisher(profile, 1, port, clock, 10 * kNsPerMs),
                                                      services(port, publisher), airspeed(clock, profile) {
    solution.attitude_valid = solution.heading_valid = at_rest;
    solution.acc_g = {0, 0, at_rest ? -1.0 : -1.2};
    solution.flags = at_rest ? 0 : flag::kAccelGate;
    sample.mag_G = {0.2, 0.05, 0.4};
    sample.acc_g = {0, 0, -1};
    calibration = std::make_unique<CanCalibrationService>(config.monitor, config.attitude, 1, solution_tap, sample_tap, heading_tap,
                                                          nullptr);
    PositionFix configured;
    position = std::make_unique<CanPositionInput>(configured, 2027.0, clock);
    services.add_consumer(*position);
    services.add_consumer(airspeed);
    services.add_extension(*calibration);
  }
  NodeConfig config;
  SimClock clock{kNsPerSecond};
  testing::MemoryCanPort port;
  CanPublisher publisher;
  CanNodeServices services;
  CanAirspeedInput airspeed;
  AttitudeSolution solution;
  SensorSample sample;
  PublishedSolutionTapQueue solution_tap;  // fed every frame, as output_publisher and
  RawSampleTapQueue sample_tap;            // sensor_acquisition do in the node
  CompassHeadingTapQueue heading_tap;      // and attitude_heading
  std::unique_ptr<CanCalibrationService> calibration;
  std::unique_ptr<CanPositionInput> position;
  std::uint64_t frame = 0;
};

void drive(Node& n, const std::uint8_t* data, std::size_t size, bool at_rest, bool canfix) {
  for (std::size_t off = 0; off + 11 <= size; off += 11) {
    const std::uint8_t* r = data + off;
    CanFrame f;
    const std::uint16_t raw_id = static_cast<std::uint16_t>(r[0] | (r[1] << 8));
    f.id = (raw_id & 0x8000) ? (raw_id & 0x7FF) : kConsumed[raw_id % (sizeof kConsumed / sizeof kConsumed[0])];
    f.dlc = static_cast<std::uint8_t>(r[2] % 9);
    for (int i = 0; i < 8; ++i) f.data[static_cast<std::size_t>(i)] = r[3 + i];
    const cal_service::State before = n.calibration->state();
    const std::size_t sent_before = n.port.sent.size();
    n.port.inbox.push_back(f);
    n.solution_tap.push(n.solution);
    n.sample_tap.push(n.sample);
    n.heading_tap.push(CompassHeading{n.clock.now_ns(), 123.0, at_rest});
    n.clock.advance_ns(10 * kNsPerMs);
    const FrameContext ctx{n.frame++, n.clock.now_ns(), 0.01};
    n.services.run(ctx);  // handles the request; the fit's completion is polled below, apart
    // CAN-FIX answers only node-specific requests (received on 1761-2015), on a node-specific channel.
    if (canfix) {
      FUZZ_CHECK(n.port.sent.size() == sent_before || (f.id > 1760 && f.id <= 2015),
                 "CAN-FIX answered a frame on 0x%x, which is no node-specific request", f.id);
      for (std::size_t i = sent_before; i < n.port.sent.size(); ++i) {
        FUZZ_CHECK(n.port.sent[i].id > 1760 && n.port.sent[i].id <= 2015, "CAN-FIX answer on 0x%x", n.port.sent[i].id);
      }
    }
    for (std::size_t i = sent_before; i < n.port.sent.size(); ++i) {
      const CanFrame& response = n.port.sent[i];
      const bool calibration_response = response.id == 129 && response.dlc == 8 && response.data[2] >= 100 && response.data[2] <= 106;
      if (calibration_response && response.data[3] != 0) {
        FUZZ_CHECK(n.calibration->state() == before, "rejected request (result %u) changed state %u -> %u",
                   response.data[3], static_cast<unsigned>(before), static_cast<unsigned>(n.calibration->state()));
      }
    }
    n.calibration->run(ctx);  // collects a sample, polls the worker (a fit may finish here)
    if (!at_rest) {
      FUZZ_CHECK(n.calibration->state() == cal_service::State::kIdle, "calibration started while not at rest");
    }
  }
  for (std::size_t i = 0; i < n.publisher.message_count(); ++i) {
    const auto ms = n.publisher.interval_ms(n.publisher.message_id(i));
    FUZZ_CHECK(ms && *ms >= 10 && *ms <= 32767, "interval of 0x%x out of range", n.publisher.message_id(i));
  }
  PositionFix fix;
  if (n.position->latest(fix) && fix.valid) {
    FUZZ_CHECK(std::isfinite(fix.lat_deg) && std::abs(fix.lat_deg) <= 90.0, "latitude %g", fix.lat_deg);
    FUZZ_CHECK(std::isfinite(fix.lon_deg) && fix.lon_deg >= -180.0 && fix.lon_deg <= 360.0, "longitude %g", fix.lon_deg);
    FUZZ_CHECK(std::isfinite(fix.alt_m), "height %g", fix.alt_m);
  }
  double tas_m_s = 0.0;
  if (n.airspeed.latest_m_s(tas_m_s)) {
    FUZZ_CHECK(std::isfinite(tas_m_s) && tas_m_s >= 0.0 && tas_m_s <= CanAirspeedInput::kMaxM_s, "airspeed %g m/s", tas_m_s);
  }
  n.port.sent.clear();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Made once: the calibration service starts its worker thread at construction, as on the node.
  static Node resting(can::Profile::kCanaerospace, true);
  static Node flying(can::Profile::kCanaerospace, false);
  static Node canfix(can::Profile::kCanfix, true);
  drive(resting, data, size, true, false);
  drive(flying, data, size, false, false);
  drive(canfix, data, size, true, true);
  return 0;
}
