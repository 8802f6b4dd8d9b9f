// After start-up the operational loop allocates nothing. This binary replaces malloc and its
// family (which operator new uses too), counts every call while `g_counting` is set, and runs the
// node's real topology through many frames.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <malloc.h>

#include "components/node_topology/node_topology.hpp"
#include "platform/linux/console_sink.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/linux/output_file.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "platform/linux/solution_csv_sink.hpp"
#include "platform/sim/sim_clock.hpp"
#include "platform/sim/sim_sensor_port.hpp"

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  count();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;
}
void* memalign(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
void free(void* p) { __libc_free(p); }
}

using namespace strapdown;

namespace {
long allocations_during(const std::function<void()>& loop) {
  g_allocations = 0;
  g_counting = true;
  loop();
  g_counting = false;
  return g_allocations.load();
}
}  // namespace

TEST(OperationalLoopAllocation, TheCounterSeesAllocations) {
  // Guard against a counter that cannot fail.
  const long n = allocations_during([] {
    void* volatile p = std::malloc(64);
    std::free(p);
    void* q = ::operator new(16);  // an explicit call: not elidable like a new-expression
    ::operator delete(q);
  });
  EXPECT_EQ(n, 2);
}

TEST(OperationalLoopAllocation, SimulatedHardwareChainAllocatesNothingAfterStartUp) {
  NodeConfig config;
  sim::ProfileOptions profile;
  profile.kind = sim::ProfileKind::kTurn;
  profile.straight_s = 5;
  profile.turn_s = 20;
  sim::Trajectory trajectory(profile);
  SimClock clock;
  MonotonicClock timer;
  sim::SimSensorPort sensor(config, trajectory, clock);
  TopologyPorts ports;
  ports.sensor = &sensor;
  ports.schedule = &clock;
  ports.timer = &timer;
  NodeTopology node(config, ports);
  std::FILE* null = std::fopen("/dev/null", "w");
  static char buffer[4096];
  std::setvbuf(null, buffer, _IOFBF, sizeof buffer);
  ConsoleSink console(null, false);
  node.add_sink(console, 10);
  node.executive().run_realtime(200);  // start-up: first frames, first prints
  const long n = allocations_during([&] { node.executive().run_realtime(6000); });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(node.executive().frame_count(), 6200u);
  std::fclose(null);
}

TEST(OperationalLoopAllocation, ReplayChainWithCsvOutputAllocatesNothingAfterStartUp) {
  NodeConfig config;
  std::vector<SensorSample> samples;
  for (int i = 0; i < 5000; ++i) {
    SensorSample s;
    s.time_ns = i * 10 * kNsPerMs;
    s.mag_G = {0.25 * std::cos(i * 0.001), -0.25 * std::sin(i * 0.001), 0.43};
    s.acc_g = {0.001 * std::sin(i * 0.1), 0.0, -1.0};
    samples.push_back(s);
  }
  RecordedSamplePort recording(samples);
  SimClock schedule;
  MonotonicClock timer;
  TopologyPorts ports;
  ports.recording = &recording;
  ports.schedule = &schedule;
  ports.timer = &timer;
  NodeTopology node(config, ports);
  OutputFile out;
  std::string error;
  ASSERT_TRUE(out.open(std::string(::testing::TempDir()) + "/alloc-solution.csv", error)) << error;
  SolutionCsvSink sink(out.get());
  node.add_sink(sink, 1);
  std::size_t i = 0;
  for (; i < 100; ++i) node.executive().run_frame(samples[i].time_ns);
  const long n = allocations_during([&] {
    for (; i < samples.size(); ++i) {
      schedule.set_ns(samples[i].time_ns);
      node.executive().run_frame(samples[i].time_ns);
    }
  });
  EXPECT_EQ(n, 0);
  ASSERT_TRUE(out.commit(error)) << error;
}
