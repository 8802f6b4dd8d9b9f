// After start-up the operational loop allocates nothing. This binary replaces malloc and its
// family (which operator new uses too), counts every call while `g_counting` is set, and runs the
// node's real topology through many frames.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <malloc.h>
#include <poll.h>
#include <sys/socket.h>
#include <thread>
#include <sys/un.h>
#include <unistd.h>

#include "topology/node_topology/node_topology.hpp"
#include "platform/linux/candump_log_port.hpp"
#include "platform/linux/console_sink.hpp"
#include "platform/linux/geomagnetic_files.hpp"
#include "platform/linux/bridge_sensor_port/bridge_sensor_port.hpp"
#include "platform/linux/iio_sensor_port/iio_sensor_port.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/linux/output_file.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "platform/linux/solution_csv_sink.hpp"
#include "platform/linux/systemd_notifier.hpp"
#include "platform/sim/sim_clock.hpp"
#include "platform/sim/sim_sensor_port.hpp"

#include "tests/support/allocation_counter.hpp"
#include "tests/support/fake_bridge.hpp"
#include "tests/support/fake_iio_tree.hpp"
#include "tests/support/ram_storage.hpp"
#include "tests/support/simulated_node.hpp"

using namespace strapdown;
using strapdown::testing::allocations_during;
using strapdown::testing::SimulatedNode;
using strapdown::testing::SimulatedNodeOptions;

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
  SimulatedNodeOptions options;
  options.flight.kind = sim::ProfileKind::kTurn;
  options.flight.straight_s = 5;
  options.flight.turn_s = 20;
  SimulatedNode simulated(config, options);
  NodeTopology& node = simulated.node;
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

TEST(OperationalLoopAllocation, ApplyingTheSwingsDeviationCoefficientsAllocatesNothing) {
  // A store holding a compass swing: attitude_heading and the AHRS correct every heading.
  strapdown::testing::RamStorage ram;
  NodeConfig config;
  config.gyro.present = true;  // the AHRS's slaving measurement is corrected too
  CalibrationStore store(ram, config.calibration.sensor_id);
  store.load();
  CalibrationRecord record;
  record.table.deviation = {1.0, -1.5, 0.5, 0.3, -0.2};
  ASSERT_EQ(store.commit(record), CommitResult::kOk);
  store.run({});
  ASSERT_TRUE(store.active().deviation.any());
  SimulatedNodeOptions options;
  options.flight.kind = sim::ProfileKind::kSwing;
  options.calibration_store = &store;
  SimulatedNode simulated(config, options);
  NodeTopology& node = simulated.node;
  node.executive().run_realtime(200);
  const long n = allocations_during([&] { node.executive().run_realtime(3000); });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(node.executive().frame_count(), 3200u);
}

TEST(OperationalLoopAllocation, SystemdKeepAlivesFromTheLoopAllocateNothing) {
  // A real notify socket, as systemd provides it: sd_notify must not allocate in the loop.
  const std::string socket_path = std::string(::testing::TempDir()) + "/alloc-notify-" + std::to_string(getpid());
  const int listener = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", socket_path.c_str());
  ASSERT_EQ(bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  setenv("NOTIFY_SOCKET", socket_path.c_str(), 1);
  setenv("WATCHDOG_USEC", "1000000", 1);
  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  SystemdNotifier notifier;  // sd_notify reads NOTIFY_SOCKET at every call: unset at the end
  ASSERT_TRUE(notifier.supervised());
  ASSERT_EQ(notifier.keep_alive_interval_ns(), 500 * kNsPerMs);

  NodeConfig config;
  sim::ProfileOptions profile;
  profile.kind = sim::ProfileKind::kCruise;
  sim::Trajectory trajectory(profile);
  SimClock clock;
  MonotonicClock timer;
  sim::SimSensorPort sensor(config, trajectory, clock);
  TopologyPorts ports;
  ports.sensor = &sensor;
  ports.schedule = &clock;
  ports.timer = &timer;
  ports.service = &notifier;
  NodeTopology node(config, ports);
  // systemd reads its socket at once; so does this thread (an AF_UNIX datagram queue holds only
  // net.unix.max_dgram_qlen = 10 datagrams, after which a sender blocks). recv allocates nothing.
  std::atomic<bool> done{false};
  std::atomic<unsigned> received{0};
  std::thread reader([&] {
    char buf[64];
    while (!done.load()) {
      pollfd p{listener, POLLIN, 0};
      if (poll(&p, 1, 10) > 0 && recv(listener, buf, sizeof buf, MSG_DONTWAIT) > 0) ++received;
    }
    while (recv(listener, buf, sizeof buf, MSG_DONTWAIT) > 0) ++received;
  });
  node.executive().run_realtime(200);  // start-up: READY and the first keep-alives
  const long n = allocations_during([&] { node.executive().run_realtime(3000); });  // 30 s of frames
  done.store(true);
  reader.join();
  EXPECT_EQ(n, 0);
  EXPECT_EQ(notifier.ready_sent(), 1u);
  EXPECT_GE(notifier.keep_alives_sent(), 60u);
  EXPECT_EQ(notifier.send_errors(), 0u);
  // What the loop sent reached the socket.
  EXPECT_EQ(received.load(), notifier.ready_sent() + notifier.keep_alives_sent());
  close(listener);
  unlink(socket_path.c_str());
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  unsetenv("WATCHDOG_PID");
}

// Issue 10: a gyro-equipped node (AHRS mode, both filters) aligning, slaved, then free through a
// turn: nothing allocates.
TEST(OperationalLoopAllocation, GyroEquippedNodeInAhrsModeAllocatesNothingAfterStartUp) {
  for (AhrsFilterKind filter : {AhrsFilterKind::kMekf, AhrsFilterKind::kMahony}) {
    NodeConfig config;
    config.gyro.present = true;
    config.ahrs.filter = filter;
    sim::ProfileOptions profile;
    profile.kind = sim::ProfileKind::kTurn;
    profile.straight_s = 30;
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
    node.executive().run_realtime(200);
    bool slaved = false, free = false;
    const long n = allocations_during([&] {
      for (int i = 0; i < 60; ++i) {
        node.executive().run_realtime(100);
        slaved |= node.latest().heading_mode == HeadingMode::kSlaved;
        free |= node.latest().heading_mode == HeadingMode::kFree;
      }
    });
    EXPECT_EQ(n, 0);
    EXPECT_TRUE(slaved) << "the counted loop really ran the AHRS slaved";
    EXPECT_TRUE(free) << "and free through the turn";
    std::fclose(null);
  }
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

TEST(OperationalLoopAllocation, IioSensorsAllocateNothingPerFrameNorWhenADeviceIsLostAndReopened) {
  const std::string root = std::string(::testing::TempDir()) + "/alloc-iio-" + std::to_string(getpid());
  strapdown::testing::FakeIioTree tree(root);
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  NodeConfig config;
  config.iio.sysfs_root = root;
  SimClock schedule;
  MonotonicClock timer;
  IioSensorPort iio(config, schedule);
  ASSERT_TRUE(iio.open(IioSensorsSpec{"hmc5883l", "mpu6050", "mpu6050"})) << iio.error();
  config.gyro.present = true;
  TopologyPorts ports;
  ports.recording = &iio;
  ports.schedule = &schedule;
  ports.timer = &timer;
  NodeTopology node(config, ports);
  TimeNs t_ns = 0;
  auto frames = [&](int count) {
    for (int i = 0; i < count; ++i) {
      t_ns += 10 * kNsPerMs;
      schedule.set_ns(t_ns);
      node.executive().run_frame(t_ns);
    }
  };
  frames(100);
  EXPECT_EQ(allocations_during([&] { frames(2000); }), 0) << "9 preads a frame, no allocation";
  EXPECT_EQ(iio.counters().read_errors, 0u);
  tree.remove_device(0);
  EXPECT_EQ(allocations_during([&] { frames(150); }), 0) << "a lost device, and a failed reopen";
  EXPECT_EQ(iio.counters().devices_lost, 1u);
  EXPECT_GE(iio.counters().reopen_attempts, 1u);
  tree.add_hmc5883l(0);
  EXPECT_EQ(allocations_during([&] { frames(150); }), 0) << "and the reopen that works";
  EXPECT_EQ(iio.counters().reopened, 1u);
  EXPECT_TRUE(iio.sensor_ok(IioSensorPort::Role::kMag));
  // Lost again and back under another number: the listing that finds it allocates nothing either.
  tree.remove_device(0);
  frames(10);
  tree.add_hmc5883l(5);
  EXPECT_EQ(allocations_during([&] { frames(150); }), 0) << "a reopen under another iio:deviceN";
  EXPECT_EQ(iio.counters().reopened, 2u);
  EXPECT_EQ(iio.counters().renumbered, 1u);
  EXPECT_STREQ(iio.current_device(IioSensorPort::Role::kMag), "iio:device5");
  std::filesystem::remove_all(root);
}

// The triggered buffer: a drain of the scans each frame, and a buffer that goes silent, is lost and
// is set up again (the sysfs writes, the listing, the character device opened anew) allocate nothing.
TEST(OperationalLoopAllocation, IioTriggeredBufferAllocatesNothingPerFrameNorWhenLostAndSetUpAgain) {
  const std::string root = std::string(::testing::TempDir()) + "/alloc-iio-buffer-" + std::to_string(getpid());
  strapdown::testing::FakeIioTree tree(root);
  tree.add_hmc5883l(0);
  tree.add_hmc5883l_buffer(0);
  tree.add_trigger(0, "strapdown-test-trig");
  tree.add_mpu6050(1);
  NodeConfig config;
  config.iio.sysfs_root = root;
  config.iio.dev_root = tree.dev_root();
  config.iio.mag_buffer_trigger = "strapdown-test-trig";
  SimClock schedule;
  MonotonicClock timer;
  // hmc5883l's scan (X, Y, Z big-endian, the timestamp at 8): 0.5 G forward, 0.4 G down; one LSB
  // of noise on X every other scan, so the stuck check stays quiet.
  std::vector<std::uint8_t> scans[2] = {{0, 10, 0x02, 0x21, 0xfe, 0x4c, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                                        {0, 11, 0x02, 0x21, 0xfe, 0x4c, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}};
  tree.push_scan(0, scans[0]);
  IioSensorPort iio(config, schedule);
  ASSERT_TRUE(iio.open(IioSensorsSpec{"hmc5883l", "mpu6050", ""})) << iio.error();
  TopologyPorts ports;
  ports.recording = &iio;
  ports.schedule = &schedule;
  ports.timer = &timer;
  NodeTopology node(config, ports);
  TimeNs t_ns = 0;
  bool feed = true;
  auto frames = [&](int count) {
    for (int i = 0; i < count; ++i) {
      t_ns += 10 * kNsPerMs;
      schedule.set_ns(t_ns);
      if (feed) tree.push_scan(0, scans[i % 2]);
      node.executive().run_frame(t_ns);
    }
  };
  frames(100);
  EXPECT_EQ(allocations_during([&] { frames(2000); }), 0) << "a drain a frame, no allocation";
  EXPECT_EQ(iio.counters().no_new_scan, 0u);
  EXPECT_EQ(iio.counters().devices_lost, 0u);
  feed = false;
  EXPECT_EQ(allocations_during([&] { frames(350); }), 0) << "silent, lost, and a set-up that finds no scan";
  EXPECT_EQ(iio.counters().devices_lost, 2u) << "lost, set up again, still silent: lost again";
  feed = true;
  EXPECT_EQ(allocations_during([&] { frames(150); }), 0) << "and the set-up that works";
  EXPECT_GE(iio.counters().reopened, 1u);
  EXPECT_TRUE(iio.sensor_ok(IioSensorPort::Role::kMag));
  std::filesystem::remove_all(root);
}

namespace {
// Counts the pulses and nothing else: the fake that rewrites the ADC's files allocates (strings,
// streams), and what is counted here is the port and the chain, not the test's fake.
class CountingStrap final : public StrapPort {
 public:
  bool pulse(StrapPulse) override {
    ++pulses;
    return true;
  }
  int pulses = 0;
};
}  // namespace

// The note's circuit: the sequencer pulses the strap and the port reads three ADC channels and the
// accelerometer every conversion; losing the ADC and reopening it allocates nothing either. (The
// GPIO strap's own writes are counted in the guest: tests/iio_vm/, the LD_PRELOAD twin.)
TEST(OperationalLoopAllocation, BridgeCircuitAllocatesNothingPerFrameNorWhenTheAdcIsLostAndReopened) {
  const std::string root = std::string(::testing::TempDir()) + "/alloc-bridge-" + std::to_string(getpid());
  strapdown::testing::FakeIioTree tree(root);
  strapdown::testing::add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  NodeConfig config;
  config.iio.sysfs_root = root;
  config.set_reset.cycle_every_frames = 2;  // both kinds of frame: full cycles and single readings
  SimClock schedule;
  MonotonicClock timer;
  CountingStrap strap;
  BridgeSensorPort bridge(config, schedule, strap);
  ASSERT_TRUE(bridge.open("ads1015", IioSensorsSpec{"", "mpu6050", "mpu6050"})) << bridge.error();
  config.gyro.present = true;
  TopologyPorts ports;
  ports.sensor = &bridge;
  ports.schedule = &schedule;
  ports.timer = &timer;
  NodeTopology node(config, ports);
  TimeNs t_ns = 0;
  auto frames = [&](int count) {
    for (int i = 0; i < count; ++i) {
      t_ns += 10 * kNsPerMs;
      schedule.set_ns(t_ns);
      node.executive().run_frame(t_ns);
    }
  };
  frames(100);
  EXPECT_EQ(allocations_during([&] { frames(2000); }), 0) << "pulses, 3 ADC and 6 IIO preads a conversion";
  EXPECT_GE(strap.pulses, 2000) << "a cycle every 2nd frame, 2 pulses each";
  EXPECT_EQ(bridge.counters().adc_read_errors, 0u);
  tree.remove_device(0);
  EXPECT_EQ(allocations_during([&] { frames(150); }), 0) << "a lost ADC, and a failed reopen";
  EXPECT_EQ(bridge.counters().adc_lost, 1u);
  EXPECT_GE(bridge.counters().adc_reopen_attempts, 1u);
  strapdown::testing::add_ads1015(tree, 0);
  EXPECT_EQ(allocations_during([&] { frames(150); }), 0) << "and the reopen that works";
  EXPECT_EQ(bridge.counters().adc_reopened, 1u);
  std::filesystem::remove_all(root);
}

namespace {
// A position that moves every frame (a GPS fix in flight): the monitor must evaluate the model
// again and again inside the counted loop.
class FlyingPosition final : public PositionPort {
 public:
  bool latest(PositionFix& out) override {
    fix_.lat_deg += 0.0005;  // ~56 m a frame: beyond recompute_distance_m every few frames
    if (fix_.lat_deg > 80.0) fix_.lat_deg = -80.0;
    out = fix_;
    return true;
  }

 private:
  PositionFix fix_{-43.5, 172.6, 3000.0, 2027.0, true};
};
}  // namespace

TEST(OperationalLoopAllocation, GeomagneticModelEvaluationInTheLoopAllocatesNothing) {
  NodeConfig config;
  config.geomagnetic.recompute_distance_m = 100.0;
  config.geomagnetic.recompute_period_s = 0.05;
  GeomagneticModel::LoadResult loaded = load_geomagnetic_model(config.geomagnetic);  // start-up
  ASSERT_TRUE(loaded.model) << loaded.error;
  FlyingPosition position;
  SimulatedNodeOptions options;
  options.flight.kind = sim::ProfileKind::kTurn;
  options.geomagnetic_model = loaded.model.get();
  options.position = &position;
  SimulatedNode simulated(config, options);
  NodeTopology& node = simulated.node;
  std::FILE* null = std::fopen("/dev/null", "w");
  static char buffer[4096];
  std::setvbuf(null, buffer, _IOFBF, sizeof buffer);
  ConsoleSink console(null, false);
  node.add_sink(console, 10);
  node.executive().run_realtime(200);
  const long loads = GeomagneticModel::load_count();
  const long evaluations_before = node.geomagnetic_monitor().counters().evaluation_count;
  const long n = allocations_during([&] { node.executive().run_realtime(3000); });
  const long evaluations = node.geomagnetic_monitor().counters().evaluation_count - evaluations_before;
  std::printf("geomagnetic model evaluated %ld times in 3000 frames: %ld allocations\n", evaluations, n);
  EXPECT_EQ(n, 0);
  EXPECT_GT(evaluations, 1000);  // the counted loop really exercised the model
  EXPECT_EQ(GeomagneticModel::load_count(), loads);
  EXPECT_FALSE(node.latest().flags & flag::kNoPosition);
  std::fclose(null);
}

// CAN (issue 5): the publisher building every DBC frame, the node services answering IDS/TIS and
// counting malformed requests, and the candump-format port writing lines, all in the loop -- the
// CAN side as the topology wires it for `strapdown run` (GPS input, latency probe, calibration
// service included with CANaerospace).
TEST(OperationalLoopAllocation, CanPublisherNodeServicesAndLogPortAllocateNothingAfterStartUp) {
  for (can::Profile profile : {can::Profile::kCanaerospace, can::Profile::kCanfix}) {
    NodeConfig config;
    config.can.profile = can::profile_name(profile);
    const std::string requests = std::string(::testing::TempDir()) + "/alloc-can-in.log";
    {
      std::FILE* in = std::fopen(requests.c_str(), "w");
      for (int i = 0; i < 50; ++i) {
        std::fprintf(in, "(%d.000000) vcan0 080#01000000\n(%d.100000) vcan0 080#010C0500046D00C8\n", 3 + i, 3 + i);
        std::fprintf(in, "(%d.200000) vcan0 080#0100\n(%d.300000) vcan0 080#00000000\n", 3 + i, 3 + i);
      }
      std::fclose(in);
    }
    SimClock clock;
    CandumpLogPort port(&clock);
    std::string error;
    ASSERT_TRUE(port.open_output("/dev/null", "vcan0", error)) << error;
    ASSERT_TRUE(port.open_input(requests, error)) << error;
    SimulatedNodeOptions options;
    options.flight.kind = sim::ProfileKind::kTurn;
    options.flight.straight_s = 5;
    options.flight.turn_s = 20;
    options.can.port = &port;
    options.can.gps_position = true;
    options.can.measure_latency = true;
    options.schedule = &clock;
    SimulatedNode simulated(config, options);
    NodeTopology& node = simulated.node;
    const CanPublisher& publisher = *node.can_publisher();
    const CanNodeServices& services = *node.can_node_services();
    node.executive().run_realtime(200);
    const long n = allocations_during([&] { node.executive().run_realtime(6000); });
    EXPECT_EQ(n, 0) << can::profile_name(profile);
    EXPECT_GT(publisher.counters().sent_count, profile == can::Profile::kCanfix ? 5000u : 15000u);
    if (profile == can::Profile::kCanaerospace) {
      EXPECT_GT(services.counters().ids_answered, 50u);
      EXPECT_GT(services.counters().tis_applied, 20u);
      EXPECT_GT(services.counters().malformed, 20u);
    }
  }
}

// Calibration over CAN (issue 5): started at rest by a request, then collecting every frame of a
// tumble, with status polls answered; the fit and commit are not in the loop (worker thread).
TEST(OperationalLoopAllocation, CalibrationCollectingOverCanAllocatesNothing) {
  NodeConfig config;
  const std::string requests = std::string(::testing::TempDir()) + "/alloc-cal-in.log";
  {
    std::FILE* in = std::fopen(requests.c_str(), "w");
    std::fprintf(in, "(0.000000) vcan0 080#01000000\n(3.000000) vcan0 080#010A640002\n");  // start at rest
    for (int i = 0; i < 100; ++i) std::fprintf(in, "(%d.%06d) vcan0 080#01006500\n", 4 + i / 4, (i % 4) * 250000);
    std::fclose(in);
  }
  SimClock clock;
  CandumpLogPort port(&clock);
  std::string error;
  ASSERT_TRUE(port.open_output("/dev/null", "vcan0", error)) << error;
  ASSERT_TRUE(port.open_input(requests, error)) << error;
  SimulatedNodeOptions options;
  options.flight.kind = sim::ProfileKind::kTumble;
  options.flight.rest_s = 4.0;
  options.can.port = &port;
  options.schedule = &clock;
  SimulatedNode simulated(config, options);
  NodeTopology& node = simulated.node;
  const CanCalibrationService& calibration = *node.can_calibration();
  node.executive().run_realtime(350);  // start-up, and the start request at 3 s
  ASSERT_EQ(calibration.state(), cal_service::State::kCollecting);
  const std::uint32_t before = calibration.status().sample_count;
  const long n = allocations_during([&] { node.executive().run_realtime(2500); });
  const std::uint32_t collected = calibration.status().sample_count - before;
  std::printf("calibration collecting: %u samples held in 2500 frames, %u requests, %ld allocations\n", collected,
              calibration.counters().requests, n);
  EXPECT_EQ(n, 0);
  EXPECT_EQ(calibration.state(), cal_service::State::kCollecting);
  EXPECT_GT(collected, 50u) << "the counted loop really collected";
  EXPECT_GT(calibration.counters().requests, 50u) << "and answered status requests";
}

// The compass swing over CAN (issue 12): started at rest, points averaged in the loop from the
// heading tap, status polls and drop-last answered; the fit and commit are the worker's.
TEST(OperationalLoopAllocation, CompassSwingPointsOverCanAllocateNothing) {
  NodeConfig config;
  strapdown::testing::RamStorage ram;
  CalibrationStore store(ram, config.calibration.sensor_id);
  store.load();
  CalibrationRecord record;
  record.table.calibrated = true;  // a swing needs a stored calibration
  record.set_sensor(config.calibration.sensor_id);
  ASSERT_EQ(store.commit(record), CommitResult::kOk);
  store.run({});
  const std::string requests = std::string(::testing::TempDir()) + "/alloc-swing-in.log";
  {
    std::FILE* in = std::fopen(requests.c_str(), "w");
    std::fprintf(in, "(0.000000) vcan0 080#01000000\n(3.000000) vcan0 080#010A640006\n");  // swing start at rest
    // Every 4 s: a point on the 000 line (2.0 s averaged), status polls, then drop it again.
    for (int k = 0; k < 6; ++k) {
      const int t = 4 + 4 * k;
      std::fprintf(in, "(%d.000000) vcan0 080#010D690000000014\n", t);
      for (int i = 0; i < 12; ++i) std::fprintf(in, "(%d.%06d) vcan0 080#01006900\n", t + i / 4, (i % 4) * 250000);
      if (k < 5) std::fprintf(in, "(%d.500000) vcan0 080#01006A00\n", t + 3);
    }
    std::fclose(in);
  }
  SimClock clock;
  CandumpLogPort port(&clock);
  std::string error;
  ASSERT_TRUE(port.open_output("/dev/null", "vcan0", error)) << error;
  ASSERT_TRUE(port.open_input(requests, error)) << error;
  SimulatedNodeOptions options;
  options.flight.kind = sim::ProfileKind::kStatic;
  options.calibration_store = &store;
  options.can.port = &port;
  options.schedule = &clock;
  SimulatedNode simulated(config, options);
  NodeTopology& node = simulated.node;
  const CanCalibrationService& calibration = *node.can_calibration();
  node.executive().run_realtime(350);  // start-up, and the start request at 3 s
  ASSERT_EQ(calibration.state(), cal_service::State::kSwing);
  const long n = allocations_during([&] { node.executive().run_realtime(2500); });
  std::printf("swing over CAN: %zu point held, %u requests, %u refused, %ld allocations\n",
              calibration.swing_points().size(), calibration.counters().requests, calibration.counters().refused, n);
  EXPECT_EQ(n, 0);
  EXPECT_EQ(calibration.state(), cal_service::State::kSwing);
  EXPECT_EQ(calibration.swing_points().size(), 1u) << "the last point taken, the five before dropped";
  EXPECT_EQ(calibration.counters().refused, 0u) << "every point averaged, every drop accepted";
  EXPECT_GT(calibration.counters().requests, 70u);
}
