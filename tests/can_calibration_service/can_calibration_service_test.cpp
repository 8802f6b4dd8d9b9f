// can_calibration_service: calibration over CAN (user-defined node services 100-104 on channel 0).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <thread>

#include "components/can_calibration_service/can_calibration_service.hpp"
#include "libraries/can_codec/can_codec.hpp"
#include "components/calibration_store/calibration_store.hpp"
#include "components/can_node_services/can_node_services.hpp"
#include "components/can_publisher/can_publisher.hpp"
#include "platform/sim/sim_clock.hpp"
#include "tests/support/memory_can_port.hpp"
#include "tests/support/ram_storage.hpp"

using namespace strapdown;
using namespace strapdown::cal_service;
using strapdown::testing::frame_of;
using strapdown::testing::MemoryCanPort;

namespace {
constexpr std::uint8_t kNode = 3;

// The node's side in miniature: the service behind CanNodeServices on a memory port, fed a
// solution and a raw sample the test controls (through the tap queues, as in the node: the
// solution before every request, the sample before every loop frame).
struct Rig {
  NodeConfig config;
  SimClock clock;
  MemoryCanPort port;
  CanPublisher publisher{can::Profile::kCanaerospace, kNode, port, clock, 10 * kNsPerMs};
  CanNodeServices services{port, publisher};
  strapdown::testing::RamStorage storage;
  CalibrationStore store{storage, "strapdown-0001"};
  AttitudeSolution solution;
  SensorSample sample;
  PublishedSolutionTapQueue solution_tap;
  RawSampleTapQueue sample_tap;
  std::unique_ptr<CanCalibrationService> cal;

  Rig() {
    solution.attitude_valid = true;
    solution.acc_g = {0, 0, -1};
    sample.flags = flag::kNoSample;
    store.load();
    cal = std::make_unique<CanCalibrationService>(config.monitor, config.attitude, kNode, solution_tap, sample_tap, &store);
    services.add_extension(*cal);
  }
  // Sends one request, returns the response (dlc 0: none).
  CanFrame ask(std::initializer_list<std::uint8_t> bytes) {
    port.sent.clear();
    port.inbox.push_back(frame_of(can::kServiceRequestId, bytes));
    solution_tap.push(solution);
    services.run(FrameContext{});
    return port.sent.empty() ? CanFrame{} : port.sent.back();
  }
  CanFrame start(std::uint8_t method = 2) { return ask({kNode, can::data_type::kUchar, kStart, 0, method}); }
  CanFrame simple(std::uint8_t service) { return ask({kNode, can::data_type::kNoData, service, 0}); }
  // One frame of the loop with a new raw sample.
  void frame_with(const SensorSample& s) {
    sample = s;
    sample_tap.push(sample);
    cal->run(FrameContext{});
  }
  // Polls the loop side until the state leaves `busy` (the worker runs on its own thread).
  State wait_while(State busy) {
    for (int i = 0; i < 5000 && cal->state() == busy; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      cal->run(FrameContext{});
    }
    return cal->state();
  }
};

Result result_of(const CanFrame& f) { return static_cast<Result>(f.data[3]); }
State state_of(const CanFrame& f) { return decode_status(f.data.data()).state; }

// A raw sample at heading/pitch/roll in a 0.5 G field, dip 60, with 80/-40/25 mG of hard iron.
SensorSample oriented(double h_deg, double p_deg, double r_deg, TimeNs t_ns) {
  const double d = M_PI / 180.0;
  const Eigen::Matrix3d c_bn = (Eigen::AngleAxisd(-r_deg * d, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(-p_deg * d, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(-h_deg * d, Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
  const Eigen::Vector3d m_n(0.25, 0.0, 0.5 * std::sin(60 * d));
  SensorSample s;
  s.time_ns = t_ns;
  s.mag_G = c_bn * (m_n * (0.5 / m_n.norm())) + Eigen::Vector3d(0.08, -0.04, 0.025);
  s.acc_g = c_bn * Eigen::Vector3d(0, 0, -1);
  return s;
}

// A tumble through every orientation, one sample per frame.
void tumble(Rig& rig, int frames) {
  for (int i = 0; i < frames; ++i) {
    const double t = i * 0.01;
    rig.frame_with(oriented(360.0 * t / 41.0, 80.0 * std::sin(2 * M_PI * t / 29.0), std::fmod(360.0 * t / 17.0, 360.0) - 180.0,
                            from_seconds(t) + 1));
  }
}
}  // namespace

TEST(CanCalibrationService, StatusWordRoundTripsThroughTheDbcLayout) {
  Status st{State::kCommitting, 42.0, 517, 12.3};
  std::uint8_t data[8] = {0xAA, 0xBB, 0xCC, 0xDD, 0, 0, 0, 0};
  encode_status(st, data);
  EXPECT_EQ(data[0], 0xAA) << "the header bytes are not touched";
  const Status back = decode_status(data);
  EXPECT_EQ(back.state, State::kCommitting);
  EXPECT_DOUBLE_EQ(back.coverage_pct, 42.0);
  EXPECT_EQ(back.sample_count, 517u);
  EXPECT_NEAR(back.residual_mG, 12.3, 1e-9);
  // state in the high nibble of byte 4, as the DBC says (CalState 39|4@0+)
  EXPECT_EQ(data[4] >> 4, 6);
  st.residual_mG = 1e6;
  encode_status(st, data);
  EXPECT_NEAR(decode_status(data).residual_mG, 204.7, 1e-9) << "saturates, never wraps";
}

TEST(CanCalibrationService, StartIsAcceptedAtRestAndAnsweredWithTheCollectingState) {
  Rig rig;
  const CanFrame r = rig.start();
  ASSERT_EQ(r.dlc, 8);
  EXPECT_EQ(r.id, can::kServiceResponseId);
  EXPECT_EQ(r.data[0], kNode);
  EXPECT_EQ(r.data[1], kDataTypeCalStatus);
  EXPECT_EQ(r.data[2], kStart);
  EXPECT_EQ(result_of(r), Result::kOk);
  EXPECT_EQ(state_of(r), State::kCollecting);
}

TEST(CanCalibrationService, StartIsRefusedWhenNotAtRestAndNothingChanges) {
  struct Case {
    const char* what;
    void (*make)(AttitudeSolution&);
  };
  const Case cases[] = {
      {"accel gate", [](AttitudeSolution& s) { s.flags |= flag::kAccelGate; }},
      {"turn gate", [](AttitudeSolution& s) { s.flags |= flag::kTurnGate; }},
      {"hold-off", [](AttitudeSolution& s) { s.flags |= flag::kHoldOff; }},
      {"|a| = 1.05 g", [](AttitudeSolution& s) { s.acc_g = {0, 0, -1.05}; }},
      {"turning at 2 deg/s", [](AttitudeSolution& s) { s.heading_rate_deg_s = 2.0; }},
      {"no attitude", [](AttitudeSolution& s) { s.attitude_valid = false; }},
      {"accelerometer fault", [](AttitudeSolution& s) { s.flags |= flag::kAccStuck; }},
  };
  for (const Case& c : cases) {
    Rig rig;
    c.make(rig.solution);
    const CanFrame r = rig.start();
    EXPECT_EQ(result_of(r), Result::kNotAtRest) << c.what;
    EXPECT_EQ(state_of(r), State::kIdle) << c.what;
    EXPECT_EQ(rig.cal->state(), State::kIdle) << c.what;
  }
  Rig tumbling;  // a tumble's 8.8 deg/s, as in the simulator
  tumbling.solution.heading_rate_deg_s = 8.8;
  EXPECT_EQ(result_of(tumbling.start()), Result::kNotAtRest);
}

TEST(CanCalibrationService, OutOfSequenceRequestsGetAnErrorAndChangeNothing) {
  Rig rig;
  for (std::uint8_t service : {kFinish, kCommit, kAbort}) {
    const CanFrame r = rig.simple(service);
    EXPECT_EQ(result_of(r), Result::kOutOfSequence) << int(service);
    EXPECT_EQ(state_of(r), State::kIdle);
  }
  rig.start();
  tumble(rig, 100);
  const std::uint32_t held = rig.cal->status().sample_count;
  EXPECT_EQ(result_of(rig.simple(kCommit)), Result::kOutOfSequence) << "commit before a fit";
  EXPECT_EQ(result_of(rig.start()), Result::kOutOfSequence) << "start while collecting";
  EXPECT_EQ(rig.cal->state(), State::kCollecting);
  EXPECT_EQ(rig.cal->status().sample_count, held) << "the second start did not restart the collection";
  EXPECT_EQ(rig.cal->counters().refused, 5u);
}

TEST(CanCalibrationService, MalformedRequestsGetAnErrorResponseAreCountedAndChangeNothing) {
  Rig rig;
  EXPECT_EQ(result_of(rig.ask({kNode, can::data_type::kUchar, kStart, 0})), Result::kMalformed) << "start without a method";
  EXPECT_EQ(result_of(rig.ask({kNode, can::data_type::kNoData, kStart, 0, 2})), Result::kMalformed) << "start not UCHAR";
  EXPECT_EQ(result_of(rig.ask({kNode, can::data_type::kUchar, kStart, 0, 2, 0, 0, 0})), Result::kMalformed) << "DLC 8";
  EXPECT_EQ(result_of(rig.ask({kNode, can::data_type::kNoData, kStatus, 0, 0})), Result::kMalformed) << "status DLC 5";
  EXPECT_EQ(result_of(rig.ask({kNode, can::data_type::kFloat, kFinish, 0})), Result::kMalformed) << "finish FLOAT";
  EXPECT_EQ(result_of(rig.start(9)), Result::kUnknownMethod);
  EXPECT_EQ(rig.cal->state(), State::kIdle);
  EXPECT_EQ(rig.services.counters().malformed, 5u);
  EXPECT_EQ(rig.publisher.counters().rx_malformed_count, 5u);
}

TEST(CanCalibrationService, BroadcastAndOtherNodesRequestsAreNeverActedOn) {
  Rig rig;
  EXPECT_EQ(rig.ask({0, can::data_type::kUchar, kStart, 0, 2}).dlc, 0) << "broadcast start: not answered";
  EXPECT_EQ(rig.ask({kNode + 1, can::data_type::kUchar, kStart, 0, 2}).dlc, 0) << "another node";
  EXPECT_EQ(rig.cal->state(), State::kIdle);
  EXPECT_EQ(rig.services.counters().malformed, 1u);
  EXPECT_EQ(rig.services.counters().other_node, 1u);
}

TEST(CanCalibrationService, CollectingTakesOneNewSamplePerFrameAndStatusReportsIt) {
  Rig rig;
  rig.start();
  tumble(rig, 1500);
  const CanFrame r = rig.simple(kStatus);
  EXPECT_EQ(result_of(r), Result::kOk);
  const Status st = decode_status(r.data.data());
  EXPECT_EQ(st.state, State::kCollecting);
  EXPECT_GT(st.sample_count, 50u);
  EXPECT_EQ(st.sample_count, rig.cal->status().sample_count);
  EXPECT_GT(st.coverage_pct, 20.0);
  const std::uint32_t before = st.sample_count;
  for (int i = 0; i < 50; ++i) rig.cal->run(FrameContext{});  // same sample again: nothing new
  EXPECT_EQ(rig.cal->status().sample_count, before);
}

TEST(CanCalibrationService, AbortForgetsTheSamplesAndReturnsToIdle) {
  Rig rig;
  rig.start();
  tumble(rig, 500);
  ASSERT_GT(rig.cal->status().sample_count, 0u);
  const CanFrame r = rig.simple(kAbort);
  EXPECT_EQ(result_of(r), Result::kOk);
  EXPECT_EQ(state_of(r), State::kIdle);
  EXPECT_EQ(rig.cal->status().sample_count, 0u);
  tumble(rig, 100);
  EXPECT_EQ(rig.cal->status().sample_count, 0u) << "idle collects nothing";
}

TEST(CanCalibrationService, FinishFitsOnTheWorkerAndCommitWritesTheStoreWhichSwapsBetweenFrames) {
  Rig rig;
  rig.start();
  tumble(rig, 6000);
  const CanFrame f = rig.simple(kFinish);
  EXPECT_EQ(result_of(f), Result::kOk);
  EXPECT_EQ(state_of(f), State::kFitting) << "finish answers at once; the fit runs off the loop";
  EXPECT_EQ(result_of(rig.simple(kAbort)), Result::kBusy);
  EXPECT_EQ(result_of(rig.start()), Result::kBusy);
  ASSERT_EQ(rig.wait_while(State::kFitting), State::kFitted) << rig.cal->fit_result().reason;
  const Status fitted = decode_status(rig.simple(kStatus).data.data());
  EXPECT_LT(fitted.residual_mG, 2.0);
  EXPECT_NEAR(1000.0 * rig.cal->fit_result().record.table.hard_iron_G.x(), 80.0, 2.0);
  EXPECT_FALSE(rig.store.active().calibrated);
  const CanFrame c = rig.simple(kCommit);
  EXPECT_EQ(result_of(c), Result::kOk);
  EXPECT_EQ(state_of(c), State::kCommitting);
  ASSERT_EQ(rig.wait_while(State::kCommitting), State::kCommitted);
  EXPECT_FALSE(rig.store.active().calibrated) << "not before the swap between frames";
  rig.store.run(FrameContext{});
  EXPECT_TRUE(rig.store.active().calibrated);
  EXPECT_TRUE(rig.store.has_active_slot());
  // The committed table is what a restart loads.
  CalibrationStore again(rig.storage, "strapdown-0001");
  ASSERT_TRUE(again.load());
  EXPECT_NEAR(1000.0 * again.active().hard_iron_G.y(), -40.0, 2.0);
  EXPECT_EQ(result_of(rig.simple(kCommit)), Result::kOutOfSequence) << "committed once";
}

TEST(CanCalibrationService, AFitWithTooFewSamplesIsRejectedWithTheReasonInTheStatus) {
  Rig rig;
  rig.start();
  tumble(rig, 20);
  rig.simple(kFinish);
  ASSERT_EQ(rig.wait_while(State::kFitting), State::kRejected);
  const CanFrame r = rig.simple(kStatus);
  EXPECT_EQ(state_of(r), State::kRejected);
  EXPECT_EQ(result_of(r), Result::kTooFewSamples);
  EXPECT_EQ(result_of(rig.simple(kCommit)), Result::kOutOfSequence) << "a rejected fit cannot be committed";
  EXPECT_EQ(rig.store.has_active_slot(), false);
  EXPECT_EQ(result_of(rig.simple(kAbort)), Result::kOk);
  EXPECT_EQ(rig.cal->state(), State::kIdle);
}

TEST(CanCalibrationService, ACommitTheStorageRefusesEndsInFailedAndKeepsTheOldCalibration) {
  Rig rig;
  rig.start();
  tumble(rig, 6000);
  rig.simple(kFinish);
  ASSERT_EQ(rig.wait_while(State::kFitting), State::kFitted);
  rig.storage.faults.fail_sync = true;
  rig.simple(kCommit);
  ASSERT_EQ(rig.wait_while(State::kCommitting), State::kFailed);
  EXPECT_EQ(result_of(rig.simple(kStatus)), Result::kCommitFailed);
  rig.store.run(FrameContext{});
  EXPECT_FALSE(rig.store.active().calibrated);
}
