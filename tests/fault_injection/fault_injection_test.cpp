// Fault injection through the ports, each with a defined outcome: within one output frame the
// heading (and where it applies pitch and roll) is published invalid with the right status bits,
// on the solution and on the CAN frames; never a stale value published as valid. Clock faults are
// counted and the schedule recovers; CAN write failures are counted and sending resumes.
#include <gtest/gtest.h>

#include "topology/node_topology/node_topology.hpp"
#include "platform/sim/sim_clock.hpp"
#include "platform/sim/sim_sensor_port.hpp"
#include "tests/support/memory_can_port.hpp"
#include "tests/support/simulated_node.hpp"

using namespace strapdown;
using strapdown::testing::MemoryCanPort;

namespace {

class CaptureSink final : public SolutionSinkPort {
 public:
  void publish(const AttitudeSolution& s, const NodeStatus& status) override {
    last = s;
    last_status = status;
    ++count;
  }
  AttitudeSolution last;
  NodeStatus last_status;
  int count = 0;
};

// The node on the simulated sensor head, flying straight and level, with its CAN side (the
// publisher at the output divisor) on a memory port: the production topology, through the
// tests' one simulated-node helper.
struct Node {
  NodeConfig config;
  SimClock clock;
  MemoryCanPort can{&clock};
  strapdown::testing::SimulatedNode simulated{config, [this] {
                                                strapdown::testing::SimulatedNodeOptions o;
                                                o.flight.kind = sim::ProfileKind::kStatic;
                                                o.flight.heading_deg = 75.0;
                                                o.wall_clock_timer = false;
                                                o.schedule = &clock;
                                                o.can.port = &can;
                                                o.can.output_divisor = config.frame.output_divisor;
                                                return o;
                                              }()};
  sim::SimSensorPort& sensor = simulated.sensor;
  NodeTopology& node = simulated.node;
  CanPublisher& publisher = *node.can_publisher();
  CaptureSink sink;

  Node() {
    node.add_sink(sink, config.frame.output_divisor);
    run(400);  // 4 s: past the start-up hold time
  }
  void run(int frames) { node.executive().run_realtime(static_cast<std::uint64_t>(frames)); }
  // Runs until one more solution has been published, at most one output frame (2 frames).
  void one_output_frame() {
    const int before = sink.count;
    for (int i = 0; i < 2 && sink.count == before; ++i) run(1);
  }
  // Service code of the newest frame of this CANaerospace ID (byte 2).
  int service_code(std::uint32_t id) const {
    const auto frames = can.sent_with_id(id);
    return frames.empty() ? -1 : frames.back().data[2];
  }
  // Runs until every listed ID has sent a frame after now (each at its own cycle time), and
  // returns whether all those frames carried a non-zero service code.
  bool next_frames_flagged(std::initializer_list<std::uint32_t> ids) {
    const TimeNs since = clock.now_ns();
    for (int i = 0; i < 200; ++i) {
      bool all_sent = true;
      for (std::uint32_t id : ids) {
        const auto f = can.sent_with_id(id);
        all_sent = all_sent && !f.empty() && f.back().timestamp_ns > since;
      }
      if (all_sent) break;
      run(1);
    }
    for (std::uint32_t id : ids) {
      for (const CanFrame& f : can.sent_with_id(id)) {
        if (f.timestamp_ns > since && f.data[2] == 0) return false;
      }
      if (can.sent_with_id(id).back().timestamp_ns <= since) return false;
    }
    return true;
  }
};

constexpr std::uint32_t kPitchId = 311, kRollId = 312, kMagneticHeadingId = 1069;

}  // namespace

TEST(FaultInjection, HealthyNodePublishesValidHeadingAndAttitude) {
  Node n;
  EXPECT_TRUE(n.sink.last.heading_valid);
  EXPECT_TRUE(n.sink.last.attitude_valid);
  EXPECT_EQ(n.service_code(kMagneticHeadingId), 0);
  EXPECT_EQ(n.service_code(kPitchId), 0);
}

TEST(FaultInjection, NoSampleFromTheAdcInvalidatesHeadingAndAttitudeWithinOneOutputFrame) {
  Node n;
  n.sensor.faults().adc_fails = true;
  n.one_output_frame();
  EXPECT_FALSE(n.sink.last.heading_valid);
  EXPECT_FALSE(n.sink.last.attitude_valid);
  EXPECT_TRUE(n.sink.last.flags & flag::kAdcFault);
  EXPECT_TRUE(n.next_frames_flagged({kMagneticHeadingId, kPitchId, kRollId}));
  // Stays invalid for as long as the fault lasts (N frames), then recovers after the hold time.
  n.run(100);
  EXPECT_FALSE(n.sink.last.heading_valid);
  n.sensor.faults().adc_fails = false;
  n.run(10);
  EXPECT_FALSE(n.sink.last.heading_valid);
  // Compass-only: the accelerometer's first samples after the fault have no history yet (rates
  // not known, then the hold), so pitch and roll wait with the heading.
  EXPECT_FALSE(n.sink.last.attitude_valid);
  EXPECT_TRUE(n.sink.last.flags & (flag::kTurnGate | flag::kHoldOff));
  n.run(300);  // window 0.8 s + hold 2 s
  EXPECT_TRUE(n.sink.last.heading_valid);
  EXPECT_TRUE(n.sink.last.attitude_valid);
}

// Compass-only, a failed magnetometer also blinds the turn detection (its rates are not known),
// and without it the accelerometer cannot be defended as a vertical: pitch and roll go invalid
// too, as "accel_or_turn", not as a sensor fault of their own.
TEST(FaultInjection, StrapDriverFailureInvalidatesTheHeadingAndTheCompassOnlyAttitude) {
  Node n;
  n.sensor.faults().strap_fails = true;
  n.one_output_frame();
  EXPECT_FALSE(n.sink.last.heading_valid);
  EXPECT_TRUE(n.sink.last.flags & flag::kStrapFault);
  EXPECT_FALSE(n.sink.last.attitude_valid);
  EXPECT_TRUE(n.sink.last.flags & flag::kTurnGate);
  EXPECT_TRUE(n.next_frames_flagged({kMagneticHeadingId}));
}

TEST(FaultInjection, SaturatedMagnetometerInvalidatesTheHeadingWithinOneOutputFrame) {
  Node n;
  n.sensor.faults().saturate_mag = true;
  n.one_output_frame();
  EXPECT_FALSE(n.sink.last.heading_valid);
  EXPECT_TRUE(n.sink.last.flags & flag::kMagSaturated);
  EXPECT_FALSE(n.sink.last.attitude_valid);  // compass-only: the turn detection is blind too
  EXPECT_TRUE(n.next_frames_flagged({kMagneticHeadingId}));
  EXPECT_EQ(n.service_code(kPitchId), 6);  // accel_or_turn
}

TEST(FaultInjection, FrozenAdcIsFlaggedAtOnceAndAsStuckAfterTheConfiguredCount) {
  Node n;
  n.sensor.faults().stuck = true;
  // A frozen ADC returns the same conversion after SET and RESET: Vset = Vreset, zero field.
  n.one_output_frame();
  EXPECT_FALSE(n.sink.last.heading_valid);
  EXPECT_TRUE(n.sink.last.flags & flag::kMagOutOfRange);
  EXPECT_FALSE(n.sink.last.flags & flag::kMagStuck);
  n.run(n.config.mag.stuck_count);
  EXPECT_FALSE(n.sink.last.heading_valid);
  EXPECT_FALSE(n.sink.last.attitude_valid);
  EXPECT_TRUE(n.sink.last.flags & flag::kMagStuck);
  EXPECT_TRUE(n.sink.last.flags & flag::kAccStuck);
}

TEST(FaultInjection, OffsetDriftingPastTheLimitRaisesTheSensorFault) {
  Node n;
  n.sensor.faults().offset_drift_mV_per_s = 0.05;  // 10 mG/s of fake field
  n.run(100);
  EXPECT_FALSE(n.sink.last.flags & flag::kOffsetDrift);
  n.run(1000);
  EXPECT_TRUE(n.sink.last.flags & flag::kOffsetDrift);
  EXPECT_FALSE(n.sink.last.heading_valid);
  EXPECT_TRUE(n.next_frames_flagged({kMagneticHeadingId}));
}

TEST(FaultInjection, RecordingWithNaNOrAGapIsPublishedInvalidNeverStale) {
  NodeConfig config;
  std::vector<SensorSample> samples(600);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    samples[i].time_ns = static_cast<TimeNs>(i) * 10 * kNsPerMs;
    const double wiggle = static_cast<double>(i % 7) - 3.0;  // a live sensor never repeats exactly
    samples[i].mag_G = {0.25 + 1e-5 * wiggle, 0.01 - 1e-5 * wiggle, 0.43 + 2e-5 * wiggle};
    samples[i].acc_g = {1e-4 * wiggle, -1e-4 * wiggle, -1.0 + 1e-5 * wiggle};
  }
  samples[400].mag_G.x() = NAN;
  class Gappy final : public PhysicalSamplePort {
   public:
    explicit Gappy(const std::vector<SensorSample>& s) : s_(s) {}
    bool read(SensorSample& out) override {
      const std::size_t i = next_++;
      if (i >= 500 && i < 510) return false;  // ten frames with no sample
      out = s_[std::min(i, s_.size() - 1)];
      return true;
    }

   private:
    const std::vector<SensorSample>& s_;
    std::size_t next_ = 0;
  } port(samples);
  SimClock schedule, timer;
  TopologyPorts ports;
  ports.recording = &port;
  ports.schedule = &schedule;
  ports.timer = &timer;
  NodeTopology node(config, ports);
  CaptureSink sink;
  node.add_sink(sink, 1);
  for (std::size_t i = 0; i < 520; ++i) {
    node.executive().run_frame(static_cast<TimeNs>(i) * 10 * kNsPerMs);
    if (i == 399) {
      EXPECT_TRUE(sink.last.heading_valid);
    }
    if (i == 400) {
      EXPECT_FALSE(sink.last.heading_valid);
      EXPECT_TRUE(sink.last.flags & flag::kMagNotFinite);
    }
    if (i >= 500 && i < 510) {
      EXPECT_FALSE(sink.last.heading_valid) << i;
      EXPECT_FALSE(sink.last.attitude_valid) << i;
      EXPECT_TRUE(sink.last.flags & flag::kNoSample) << i;
    }
  }
  EXPECT_EQ(sink.last_status.missed_sample_count, 10u);
}

TEST(FaultInjection, ClockJumpsAreCountedAndTheScheduleRecovers) {
  Node n;
  const int published = n.sink.count;
  n.clock.set_ns(n.clock.now_ns() + 30 * kNsPerSecond);  // forward
  n.run(50);
  n.clock.set_ns(n.clock.now_ns() - 20 * kNsPerSecond);  // backward
  n.run(50);
  n.run(2);  // the status message of the frame after
  EXPECT_EQ(n.node.status().clock_jump_count, 2u);
  EXPECT_EQ(n.sink.count - published, 51);  // every output frame still published
  // The monitor restarts its hold time after the backward jump; then the heading is good again.
  n.run(300);
  EXPECT_TRUE(n.sink.last.heading_valid) << "flags " << n.sink.last.flags;
}

TEST(FaultInjection, LateFrameIsCountedAsAnOverrunAndReportedInTheStatus) {
  Node n;
  class Slow final : public SolutionSinkPort {
   public:
    explicit Slow(SimClock& c) : c_(c) {}
    void publish(const AttitudeSolution&, const NodeStatus&) override {
      if (stall) c_.advance_ns(45 * kNsPerMs);
      stall = false;
    }
    bool stall = false;

   private:
    SimClock& c_;
  };
  // A new node with the stalling sink (sinks are added before the loop starts).
  NodeConfig config;
  sim::ProfileOptions p;
  sim::Trajectory trajectory(p);
  SimClock clock, timer;
  sim::SimSensorPort sensor(config, trajectory, clock);
  TopologyPorts ports;
  ports.sensor = &sensor;
  ports.schedule = &clock;
  ports.timer = &timer;
  NodeTopology node(config, ports);
  Slow slow(clock);
  CaptureSink capture;
  node.add_sink(slow, 1);
  node.add_sink(capture, 1);
  node.executive().run_realtime(100);
  slow.stall = true;
  node.executive().run_realtime(10);
  EXPECT_EQ(node.executive().frame_late_count(), 1u);
  EXPECT_GE(capture.last_status.overrun_count, 1u);
  EXPECT_EQ(capture.last_status.frame_late_count, 1u);
  // The schedule goes on at its period: 20 more frames take 200 ms of schedule time.
  const TimeNs before = clock.now_ns();
  node.executive().run_realtime(20);
  EXPECT_NEAR(static_cast<double>(clock.now_ns() - before), 200e6, 1e6);
}

TEST(FaultInjection, CanWritesFailingForSecondsAreCountedAndSendingResumes) {
  Node n;
  const std::size_t sent_before = n.can.sent_with_id(kMagneticHeadingId).size();
  n.can.fail_next(5000, CanSendResult::kDroppedFull);  // ENOBUFS for every frame for seconds
  n.run(300);  // 3 s
  EXPECT_EQ(n.can.sent_with_id(kMagneticHeadingId).size(), sent_before);
  EXPECT_GT(n.publisher.counters().dropped_count, 500u);
  EXPECT_EQ(n.node.executive().frame_count(), 700u);  // the loop kept its period
  n.can.fail_next(0, CanSendResult::kDroppedFull);
  n.run(100);
  const auto after = n.can.sent_with_id(kMagneticHeadingId);
  EXPECT_GT(after.size(), sent_before + 10);
  EXPECT_EQ(after.back().data[2], 0);  // the newest value, good
}
