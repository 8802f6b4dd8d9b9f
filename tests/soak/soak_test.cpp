// Soak and determinism: a simulated 24 h flight through the real topology and executive, run
// faster than real time. After start-up nothing allocates, every counter and the set/reset
// offset estimate stay bounded, and the same input gives bit-identical output twice.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <thread>

#include "topology/node_topology/node_topology.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/sim/sim_clock.hpp"
#include "platform/sim/sim_sensor_port.hpp"
#include "tests/support/allocation_counter.hpp"
#include "tests/support/simulated_node.hpp"

using namespace strapdown;
using strapdown::testing::allocations_during;

namespace {

// FNV-1a over every published solution's bytes that a user sees: a bit flip anywhere changes it.
class HashingSink final : public SolutionSinkPort {
 public:
  void publish(const AttitudeSolution& s, const NodeStatus& /*status*/) override {
    mix(&s.time_ns, sizeof s.time_ns);
    for (double v : {s.heading_mag_deg, s.heading_true_deg, s.pitch_deg, s.roll_deg, s.heading_rate_deg_s,
                     s.field_strength_G, s.dip_deg}) {
      mix(&v, sizeof v);
    }
    mix(&s.flags, sizeof s.flags);
    const unsigned char valid = static_cast<unsigned char>(s.heading_valid | (s.attitude_valid << 1));
    mix(&valid, 1);
    ++count;
    if (s.heading_valid) ++valid_count;
  }
  std::uint64_t hash = 1469598103934665603ull;
  std::uint64_t count = 0;
  std::uint64_t valid_count = 0;

 private:
  void mix(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) hash = (hash ^ b[i]) * 1099511628211ull;
  }
};

struct FlightResult {
  std::uint64_t hash = 0, published = 0, valid = 0, frames = 0;
  long allocations = -1;
  NodeStatus status;
  Eigen::Vector3d first_offset_mG{0, 0, 0}, last_offset_mG{0, 0, 0};
  std::uint32_t cycles = 0;
};

NodeConfig soak_config(double hours) {
  NodeConfig c;
  c.sim.temp_start_C = 20.0;
  c.sim.temp_rate_C_per_s = 40.0 / (hours * 3600.0);  // 20 -> 60 degC over the flight
  return c;
}

FlightResult fly(const NodeConfig& config, double hours, bool count_allocations) {
  strapdown::testing::SimulatedNodeOptions options;
  options.flight.kind = sim::ProfileKind::kCruise;
  options.flight.gust_g = 0.01;           // light turbulence, below the 0.03 g gate
  options.flight.speed_change_kt = 2.0;   // gentle speed changes
  options.flight.heading_deg = 123.0;
  strapdown::testing::SimulatedNode simulated(config, options);
  NodeTopology& node = simulated.node;
  HashingSink sink;
  node.add_sink(sink, config.frame.output_divisor);
  FlightResult r;
  const auto frames = static_cast<std::uint64_t>(hours * 3600.0 * config.frame.rate_Hz);
  node.executive().run_realtime(200);  // start-up
  r.first_offset_mG = node.sequencer()->tracked_offset_mG();
  auto loop = [&] { node.executive().run_realtime(frames - 200); };
  if (count_allocations) {
    r.allocations = allocations_during(loop);
  } else {
    loop();
  }
  r.hash = sink.hash;
  r.published = sink.count;
  r.valid = sink.valid_count;
  r.frames = node.executive().frame_count();
  r.status = node.status();
  r.last_offset_mG = node.sequencer()->tracked_offset_mG();
  r.cycles = node.sequencer()->counters().cycle_count;
  return r;
}

}  // namespace

TEST(Soak, TwentyFourHourFlightAllocatesNothingAndKeepsEveryCounterBounded) {
  const double hours = 24.0;
  const NodeConfig config = soak_config(hours);
  const FlightResult r = fly(config, hours, true);
  const std::uint64_t frames = static_cast<std::uint64_t>(hours * 3600 * 100);
  std::printf("24 h: %llu frames, %llu published (%.1f %% heading valid), offset %.2f/%.2f/%.2f mG -> %.2f/%.2f/%.2f mG, "
              "overruns %u\n",
              static_cast<unsigned long long>(r.frames), static_cast<unsigned long long>(r.published),
              100.0 * static_cast<double>(r.valid) / static_cast<double>(r.published), r.first_offset_mG.x(),
              r.first_offset_mG.y(), r.first_offset_mG.z(), r.last_offset_mG.x(), r.last_offset_mG.y(),
              r.last_offset_mG.z(), r.status.overrun_count);
  EXPECT_EQ(r.allocations, 0);
  EXPECT_EQ(r.frames, frames);
  EXPECT_EQ(r.published, frames / 2);
  EXPECT_EQ(r.cycles, frames);  // a full set/reset cycle every frame, none lost
  EXPECT_EQ(r.status.queue_overflow_count, 0u);
  EXPECT_EQ(r.status.missed_sample_count, 0u);
  EXPECT_EQ(r.status.clock_jump_count, 0u);
  EXPECT_EQ(r.status.frame_late_count, 0u);
  // The offset moved with the 40 degC ramp (0.002 mV/degC on a 5 mV/G bridge: 16 mG on x) and
  // no further: the tracker neither wanders nor winds up.
  const Eigen::Vector3d moved = r.last_offset_mG - r.first_offset_mG;
  EXPECT_NEAR(moved.x(), 16.0, 1.0);
  EXPECT_NEAR(moved.y(), -16.0, 1.0);
  EXPECT_NEAR(moved.z(), 8.0, 1.0);
  EXPECT_FALSE(r.status.flags & (flag::kMagFaults | flag::kAccFaults));
  // Gusts and the speed changes make some of it invalid, and the gates open again: the speed
  // changes' acceleration error swings the compass heading +/-1.4 deg at up to 0.2 deg/s, which
  // the gentle-turn gate (monitor.sustained_turn_rate_deg_s, 0.15 deg/s) cannot tell from a turn
  // -- the accelerometer's pitch is 1-2 deg off then too. Measured here: valid 33.0 %. The same
  // cruise for 600 s (simulate --profile cruise --gust-g 0.01 --speed-change-kt 2 --heading-deg
  // 123): valid 32.7 %, before that gate 99.5 % with up to 2.7 deg of attitude error on valid samples.
  EXPECT_GT(r.valid, r.published / 4);
  EXPECT_LT(r.valid, r.published * 9 / 10);
}

TEST(Soak, TheSameFlightTwiceGivesBitIdenticalOutput) {
  const NodeConfig config = soak_config(1.0);
  FlightResult a, b;
  std::thread other([&] { b = fly(config, 1.0, false); });
  a = fly(config, 1.0, false);
  other.join();
  EXPECT_EQ(a.published, 180000u);
  EXPECT_EQ(a.hash, b.hash);
  // ...and the hash does see a difference: another seed gives another flight.
  NodeConfig reseeded = config;
  reseeded.sim.seed = 2;
  EXPECT_NE(fly(reseeded, 0.01, false).hash, fly(config, 0.01, false).hash);
}
