// can_calibration_service: calibration over CAN and the compass swing (user-defined node services 100-106 on channel 0).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <thread>

#include "components/can_calibration_service/can_calibration_service.hpp"
#include "components/attitude_heading/attitude_heading.hpp"
#include "libraries/can_frames/can_frames.hpp"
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
  CompassHeadingTapQueue heading_tap;
  std::unique_ptr<CanCalibrationService> cal;

  Rig() {
    solution.attitude_valid = true;
    solution.acc_g = {0, 0, -1};
    sample.flags = flag::kNoSample;
    store.load();
    cal = std::make_unique<CanCalibrationService>(config.monitor, config.attitude, kNode, solution_tap, sample_tap, heading_tap, &store);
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

// ---- The compass swing over CAN (services 100 method 6, 105, 106; then 102, 103) ----
namespace {
// The node's heading chain in miniature for a swing: raw samples through attitude_heading, which
// applies the store's calibration -- the deviation included -- to the published heading and taps
// the heading before the deviation for the service. accel_monitor's verdict is the test's: valid
// at rest, a turn gate while "moving".
struct SwingRig : Rig {
  SampleQueue samples_in;
  SolutionQueue solutions_out;
  AttitudeHeading attitude{config.attitude, store, samples_in, solutions_out, &heading_tap};
  TimeNs t_ns = 1;
  double last_sensed_deg = 0.0;

  explicit SwingRig(bool calibrated = true) {
    if (!calibrated) return;
    CalibrationRecord record;
    record.table.hard_iron_G = {0.08, -0.04, 0.025};  // oriented()'s iron: the compass then reads true
    record.table.calibrated = true;
    record.method = CalibrationMethod::kEllipsoid;
    record.set_sensor("strapdown-0001");
    EXPECT_EQ(store.commit(record), CommitResult::kOk);
    store.run(FrameContext{});
    EXPECT_TRUE(store.active().calibrated);
  }
  // One loop frame with the sensor reading this heading (0.01 s on).
  void frame_at(double sensed_deg, bool moving = false) {
    last_sensed_deg = sensed_deg;
    samples_in.push(oriented(sensed_deg, 0, 0, t_ns));
    attitude.run(FrameContext{0, t_ns, 0.01});
    AttitudeSolution out;
    solutions_out.pop_latest(out);
    out.heading_valid = !moving;
    if (moving) out.flags |= flag::kTurnGate;
    solution = out;
    solution_tap.push(out);
    cal->run(FrameContext{});
    t_ns += 10 * kNsPerMs;
  }
  // Towed round onto a heading at 30 deg/s (moving), then 3 s still.
  void tow_to(double sensed_deg) {
    const double step_deg = std::remainder(sensed_deg - last_sensed_deg, 360.0);
    const int turning = static_cast<int>(std::ceil(std::abs(step_deg) / 0.3));
    const double from_deg = last_sensed_deg;
    for (int i = 1; i <= turning; ++i) frame_at(from_deg + step_deg * i / turning, /*moving=*/true);
    for (int i = 0; i < 300; ++i) frame_at(sensed_deg);
  }
  CanFrame point(double heading_deg, double average_s) {
    const auto h = static_cast<std::uint16_t>(std::lround(heading_deg * 100.0));
    const auto a = static_cast<std::uint16_t>(std::lround(average_s * 10.0));
    // USHORT2, big-endian as CANaerospace: SwingHeading 39|16 x0.01 deg, SwingAverageTime 55|16 x0.1 s
    return ask({kNode, can::data_type::kUshort2, kSwingPoint, 0, static_cast<std::uint8_t>(h >> 8),
                static_cast<std::uint8_t>(h & 0xFF), static_cast<std::uint8_t>(a >> 8), static_cast<std::uint8_t>(a & 0xFF)});
  }
  SwingStatus swing_query() { return decode_swing_status(simple(kSwingPoint).data.data()); }
};

// What the compass reads at a magnetic heading: 1.5 deg lubber line, 2 deg of fore-and-aft
// iron, 1 deg of soft iron (the deviation as a function of the magnetic heading).
double sensed_at(double magnetic_deg) {
  const double m = magnetic_deg * M_PI / 180.0;
  return magnetic_deg + 1.5 + 2.0 * std::sin(m) - 1.0 * std::cos(2 * m);
}

// Tows the aircraft onto the line, lets it settle 3 s, asks for the point and runs frames until
// the node has averaged it; returns the state afterwards.
State take_point(SwingRig& rig, double magnetic_deg, double average_s = 1.0) {
  rig.tow_to(sensed_at(magnetic_deg));
  const CanFrame r = rig.point(magnetic_deg, average_s);
  EXPECT_EQ(result_of(r), Result::kOk);
  EXPECT_EQ(r.data[1], kDataTypeSwingStatus);
  for (int i = 0; i < 10000 && rig.cal->state() == State::kSwingMeasuring; ++i) rig.frame_at(sensed_at(magnetic_deg));
  return rig.cal->state();
}

// A whole 12-point swing, fitted and committed; the store swapped. Returns the coefficients.
DeviationCoefficients swing_and_commit(SwingRig& rig) {
  EXPECT_EQ(result_of(rig.start(kMethodSwing)), Result::kOk);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(take_point(rig, 30.0 * i), State::kSwing);
  EXPECT_EQ(result_of(rig.simple(kFinish)), Result::kOk);
  EXPECT_EQ(rig.wait_while(State::kFitting), State::kFitted) << rig.cal->swing_fit().reason;
  EXPECT_EQ(result_of(rig.simple(kCommit)), Result::kOk);
  EXPECT_EQ(rig.wait_while(State::kCommitting), State::kCommitted);
  rig.store.run(FrameContext{});
  return rig.store.active().deviation;
}
}  // namespace

TEST(CanCalibrationService, SwingWordRoundTripsThroughTheDbcLayout) {
  SwingStatus st{State::kSwingMeasuring, 11, 123.45, 0.35};
  std::uint8_t data[8] = {0xAA, 0xBB, 0xCC, 0xDD, 0, 0, 0, 0};
  encode_swing_status(st, data);
  EXPECT_EQ(data[3], 0xDD) << "the header bytes are not touched";
  const SwingStatus back = decode_swing_status(data);
  EXPECT_EQ(back.state, State::kSwingMeasuring);
  EXPECT_EQ(back.points, 11u);
  EXPECT_NEAR(back.indicated_deg, 123.45, 1e-9);
  EXPECT_NEAR(back.spread_deg, 0.35, 1e-9);
  // state in the high nibble of byte 4, points in the next 6 bits (SwingPointCount 35|6@0+)
  EXPECT_EQ(data[4] >> 4, 10);
  EXPECT_EQ(((data[4] & 0x0F) << 2) | (data[5] >> 6), 11);
}

TEST(CanCalibrationService, SwingStartNeedsAStoredCalibrationAndRest) {
  SwingRig uncalibrated(false);
  EXPECT_EQ(result_of(uncalibrated.start(kMethodSwing)), Result::kNotCalibrated);
  EXPECT_EQ(uncalibrated.cal->state(), State::kIdle);
  SwingRig rig;
  rig.frame_at(10.0, /*moving=*/true);
  EXPECT_EQ(result_of(rig.start(kMethodSwing)), Result::kNotAtRest) << "refused in flight";
  EXPECT_EQ(rig.cal->state(), State::kIdle);
  for (int i = 0; i < 100; ++i) rig.frame_at(10.0);
  const CanFrame r = rig.start(kMethodSwing);
  EXPECT_EQ(result_of(r), Result::kOk);
  EXPECT_EQ(state_of(r), State::kSwing);
  EXPECT_EQ(result_of(rig.start(2)), Result::kOutOfSequence) << "a calibration does not start over a swing";
}

TEST(CanCalibrationService, SwingPointIsTheAverageAtRestOfTheHeadingWithoutTheStoredDeviation) {
  SwingRig rig;
  // A deviation already stored: the published heading is corrected by it, the point must not be.
  CalibrationRecord record = rig.store.active_record();
  record.table.deviation.a_deg = 4.0;
  ASSERT_EQ(rig.store.commit(record), CommitResult::kOk);
  rig.store.run(FrameContext{});
  for (int i = 0; i < 100; ++i) rig.frame_at(sensed_at(90.0));
  ASSERT_EQ(result_of(rig.start(kMethodSwing)), Result::kOk);
  EXPECT_EQ(take_point(rig, 90.0), State::kSwing);
  const SwingStatus st = rig.swing_query();
  EXPECT_EQ(st.points, 1u);
  EXPECT_NEAR(st.indicated_deg, sensed_at(90.0), 0.02) << "the compass itself (the published heading is 4 deg less)";
  EXPECT_NEAR(rig.solution.heading_mag_deg, sensed_at(90.0) - 4.0, 0.02);
  EXPECT_LT(st.spread_deg, 0.05);
  EXPECT_DOUBLE_EQ(rig.cal->swing_points().point(0).magnetic_deg, 90.0);
  EXPECT_DOUBLE_EQ(rig.cal->swing_points().point(0).indicated_deg, st.indicated_deg) << "stored as reported";
}

TEST(CanCalibrationService, SwingPointAveragesANoisyHeadingOverItsTimeAndMovementRestartsTheWindow) {
  SwingRig rig;
  for (int i = 0; i < 300; ++i) rig.frame_at(200.0);
  ASSERT_EQ(result_of(rig.start(kMethodSwing)), Result::kOk);
  ASSERT_EQ(result_of(rig.point(200.0, 2.0)), Result::kOk);
  // A 1 Hz +-0.2 deg square wave about 200.1 (slow enough to pass the 0.1 s filters, small
  // enough to stay below the turn gate): 1.5 s of it at rest, a bump (the window starts again),
  // then the node needs 2 s more -- two whole periods, whose mean is 200.1.
  int frame = 0;
  auto wave_deg = [&frame] { return 200.1 + ((frame / 50) % 2 ? 0.2 : -0.2); };
  for (; frame < 150; ++frame) rig.frame_at(wave_deg());
  rig.frame_at(wave_deg(), /*moving=*/true);
  ++frame;
  EXPECT_EQ(rig.cal->state(), State::kSwingMeasuring);
  int after_bump = 0;
  for (; rig.cal->state() == State::kSwingMeasuring && after_bump < 1000; ++frame, ++after_bump) rig.frame_at(wave_deg());
  EXPECT_EQ(rig.cal->state(), State::kSwing);
  EXPECT_NEAR(after_bump, 200, 2) << "2 s of rest after the bump, not 2 s since the request";
  const SwingStatus st = rig.swing_query();
  EXPECT_NEAR(st.indicated_deg, 200.1, 0.02) << "the mean";
  EXPECT_GT(st.spread_deg, 0.1) << "the square wave is seen";
  EXPECT_LT(st.spread_deg, 0.25);
}

TEST(CanCalibrationService, SwingPointIsRefusedWhileMovingOrInFlight) {
  SwingRig rig;
  for (int i = 0; i < 100; ++i) rig.frame_at(0.0);
  ASSERT_EQ(result_of(rig.start(kMethodSwing)), Result::kOk);
  rig.frame_at(0.0, /*moving=*/true);
  EXPECT_EQ(result_of(rig.point(0.0, 1.0)), Result::kNotAtRest) << "refused at once";
  EXPECT_EQ(rig.cal->state(), State::kSwing);
  // Accepted at rest, then never still again: refused after the node's rest timeout.
  rig.frame_at(0.0);
  ASSERT_EQ(result_of(rig.point(0.0, 1.0)), Result::kOk);
  const int timeout_frames = static_cast<int>(kSwingRestTimeout_s * 100);
  for (int i = 0; i < timeout_frames - 10; ++i) rig.frame_at(std::fmod(i * 0.05, 360.0), /*moving=*/true);
  EXPECT_EQ(rig.cal->state(), State::kSwingMeasuring);
  for (int i = 0; i < 20; ++i) rig.frame_at(0.0, /*moving=*/true);
  EXPECT_EQ(rig.cal->state(), State::kSwing);
  const CanFrame q = rig.simple(kSwingPoint);
  EXPECT_EQ(result_of(q), Result::kNotAtRest) << "the swing status says why";
  EXPECT_EQ(decode_swing_status(q.data.data()).points, 0u);
  EXPECT_GE(rig.cal->counters().refused, 1u);
}

TEST(CanCalibrationService, SwingFinishIsRefusedWithFewerThanEightPointsAndDropLastForgetsOne) {
  SwingRig rig;
  for (int i = 0; i < 100; ++i) rig.frame_at(0.0);
  ASSERT_EQ(result_of(rig.start(kMethodSwing)), Result::kOk);
  EXPECT_EQ(result_of(rig.simple(kSwingDropLast)), Result::kOutOfSequence) << "nothing to drop";
  for (int i = 0; i < 8; ++i) ASSERT_EQ(take_point(rig, 45.0 * i), State::kSwing);
  const CanFrame d = rig.simple(kSwingDropLast);
  EXPECT_EQ(result_of(d), Result::kOk);
  EXPECT_EQ(d.data[1], kDataTypeSwingStatus);
  EXPECT_EQ(decode_swing_status(d.data.data()).points, 7u);
  EXPECT_NEAR(decode_swing_status(d.data.data()).indicated_deg, sensed_at(270.0), 0.02) << "the last point is now 270's";
  const CanFrame f = rig.simple(kFinish);
  EXPECT_EQ(result_of(f), Result::kTooFewSwingPoints);
  EXPECT_EQ(state_of(f), State::kSwing) << "nothing changed";
  EXPECT_EQ(decode_status(f.data.data()).sample_count, 7u);
  ASSERT_EQ(take_point(rig, 315.0), State::kSwing);
  EXPECT_EQ(result_of(rig.simple(kFinish)), Result::kOk);
  EXPECT_EQ(rig.wait_while(State::kFitting), State::kFitted) << rig.cal->swing_fit().reason;
  EXPECT_EQ(result_of(rig.simple(kAbort)), Result::kOk);
  EXPECT_EQ(rig.cal->state(), State::kIdle);
  EXPECT_FALSE(rig.store.active().deviation.any()) << "an aborted swing stores nothing";
}

TEST(CanCalibrationService, SwingCommitStoresTheDeviationAndReSwingingConvergesInsteadOfFittingTheResidual) {
  SwingRig rig;
  for (int i = 0; i < 100; ++i) rig.frame_at(0.0);
  const DeviationCoefficients first = swing_and_commit(rig);
  EXPECT_NEAR(first.a_deg, 1.5, 0.2);
  EXPECT_NEAR(first.b_deg, 2.0, 0.2);
  EXPECT_NEAR(first.e_deg, -1.0, 0.2);
  EXPECT_EQ(rig.store.active_record().swing_points, 12u);
  EXPECT_LT(rig.store.active_record().swing_max_residual_deg, 0.2);
  // The loop applies it: the published heading on the 120 line is 120 now.
  rig.tow_to(sensed_at(120.0));
  EXPECT_NEAR(rig.solution.heading_mag_deg, 120.0, 0.2);
  // Swung again with the coefficients in use: the same compass, the same coefficients (a swing
  // of the corrected heading would fit about zero and store that).
  const DeviationCoefficients second = swing_and_commit(rig);
  EXPECT_NEAR(second.a_deg, first.a_deg, 1e-6);
  EXPECT_NEAR(second.b_deg, first.b_deg, 1e-6);
  EXPECT_NEAR(second.c_deg, first.c_deg, 1e-6);
  EXPECT_NEAR(second.d_deg, first.d_deg, 1e-6);
  EXPECT_NEAR(second.e_deg, first.e_deg, 1e-6);
  EXPECT_TRUE(rig.store.active().calibrated) << "the iron calibration is kept";
  EXPECT_NEAR(rig.store.active().hard_iron_G.x(), 0.08, 1e-12);
}

TEST(CanCalibrationService, SwingRequestsOutOfSequenceOrMalformedChangeNothing) {
  SwingRig rig;
  for (int i = 0; i < 100; ++i) rig.frame_at(0.0);
  EXPECT_EQ(result_of(rig.point(0.0, 1.0)), Result::kOutOfSequence) << "no swing started";
  ASSERT_EQ(result_of(rig.start(kMethodSwing)), Result::kOk);
  EXPECT_EQ(result_of(rig.point(360.0, 1.0)), Result::kMalformed) << "heading beyond 359.99";
  EXPECT_EQ(result_of(rig.point(10.0, 0.0)), Result::kMalformed) << "no averaging time";
  EXPECT_EQ(result_of(rig.ask({kNode, can::data_type::kUchar, kSwingPoint, 0, 1})), Result::kMalformed);
  EXPECT_EQ(rig.cal->state(), State::kSwing);
  ASSERT_EQ(result_of(rig.point(0.0, 1.0)), Result::kOk);
  EXPECT_EQ(result_of(rig.point(30.0, 1.0)), Result::kOutOfSequence) << "one point at a time";
  EXPECT_EQ(result_of(rig.simple(kFinish)), Result::kOutOfSequence) << "not while averaging";
  EXPECT_EQ(result_of(rig.simple(kAbort)), Result::kOk);
  EXPECT_EQ(rig.cal->state(), State::kIdle);
  EXPECT_EQ(rig.cal->swing_points().size(), 0u);
}
