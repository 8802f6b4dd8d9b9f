// The note's circuit on a fake sysfs tree (tests/support/fake_bridge.hpp): the bridges on an IIO
// ADC's voltage channels, a fake strap that flips the bridges' outputs as a real strap does, the
// accelerometer from IIO; the set/reset sequencer and sensor_acquisition on top, as in the node.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "components/sensor_acquisition/sensor_acquisition.hpp"
#include "components/set_reset_sequencer/set_reset_sequencer.hpp"
#include "interfaces/flags.hpp"
#include "platform/linux/bridge_sensor_port/bridge_sensor_port.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "platform/sim/sim_clock.hpp"
#include "tests/support/csv_table.hpp"
#include "tests/support/fake_bridge.hpp"
#include "tests/support/fake_iio_tree.hpp"
#include "topology/sensor_chain/sensor_chain.hpp"

using namespace strapdown;
using strapdown::testing::add_ads1015;
using strapdown::testing::FakeBridgeStrap;
using strapdown::testing::FakeIioTree;
using strapdown::testing::run_strapdown;
using strapdown::testing::TempDir;
using ::testing::HasSubstr;

namespace {

NodeConfig config_at(const FakeIioTree& tree) {
  NodeConfig config;
  config.iio.sysfs_root = tree.root();
  config.mag.stuck_count = 0;  // the fake field holds still
  config.acc.stuck_count = 0;
  return config;
}

IioSensorsSpec tilt(const std::string& acc = "mpu6050", const std::string& gyro = "") {
  return IioSensorsSpec{"", acc, gyro};
}

// The sequencer and acquisition of the node, on this port, one frame at a time.
struct Chain {
  Chain(const NodeConfig& config, SensorPort& port, SimClock& clock_)
      : clock(clock_),
        sequencer(config.set_reset, config.mag, port, clock, measurements),
        acquisition(config.mag, config.acc, config.temp, config.attitude, &measurements, nullptr, samples) {}
  SensorSample frame() {
    const FrameContext context{index++, clock.now_ns(), 0.01};
    run_through_wake_ups(sequencer, context, clock);
    acquisition.run(context);
    SensorSample s;
    samples.pop_latest(s);
    clock.advance_ns(10 * kNsPerMs);
    return s;
  }
  SimClock& clock;
  MeasurementQueue measurements;
  SampleQueue samples;
  SetResetSequencer sequencer;
  SensorAcquisition acquisition;
  std::uint64_t index = 0;
};

void expect_near(const Eigen::Vector3d& v, const Eigen::Vector3d& expected, double tolerance) {
  EXPECT_NEAR(v.x(), expected.x(), tolerance);
  EXPECT_NEAR(v.y(), expected.y(), tolerance);
  EXPECT_NEAR(v.z(), expected.z(), tolerance);
}

}  // namespace

TEST(BridgeSensorsText, AdcStrapAndTiltFromTheTextTheRestFromTheConfig) {
  BridgeConfig config;
  config.acc = "bmc150_accel";
  config.strap_set_level = 0;
  config.strap_reset_level = 1;
  std::string error;
  auto spec = parse_bridge_sensors("ads1015@1-0049,gpiochip2:7/9;iio:mpu6050,mpu6050", config, error);
  ASSERT_TRUE(spec) << error;
  EXPECT_EQ(spec->adc, "ads1015@1-0049");
  EXPECT_EQ(spec->strap.chip, "gpiochip2");
  EXPECT_EQ(spec->strap.set_line, 7);
  EXPECT_EQ(spec->strap.reset_line, 9);
  EXPECT_EQ(spec->strap.set_level, 0);  // levels only from the config
  EXPECT_EQ(spec->tilt.acc, "mpu6050");
  EXPECT_EQ(spec->tilt.gyro, "mpu6050");
  EXPECT_TRUE(spec->tilt.mag.empty());
  spec = parse_bridge_sensors("ads1015", config, error);
  ASSERT_TRUE(spec) << error;
  EXPECT_EQ(spec->strap.chip, "gpiochip0");
  EXPECT_EQ(spec->strap.set_line, 0);
  EXPECT_EQ(spec->strap.reset_line, -1);
  EXPECT_EQ(spec->tilt.acc, "bmc150_accel");
  spec = parse_bridge_sensors("ads1015,/dev/gpiochip1:3", config, error);
  ASSERT_TRUE(spec) << error;
  EXPECT_EQ(spec->strap.chip, "/dev/gpiochip1");
  EXPECT_EQ(spec->strap.set_line, 3);
}

TEST(BridgeSensorsText, MalformedTextIsAnErrorShowingTheForm) {
  BridgeConfig config;
  config.acc = "mpu6050";
  std::string error;
  for (const char* bad : {"ads1015,gpiochip0", "ads1015,gpiochip0:x", "ads1015,gpiochip0:3/3", "ads1015,:3",
                          "a,b,c", "ads1015;mpu6050", "ads1015;iio:", "ads1015;iio:a,b,c"}) {
    EXPECT_FALSE(parse_bridge_sensors(bad, config, error)) << bad;
    EXPECT_THAT(error, HasSubstr("bridge:")) << bad;
  }
  config.acc.clear();
  EXPECT_FALSE(parse_bridge_sensors("ads1015", config, error));
  EXPECT_THAT(error, HasSubstr("no accelerometer"));
}

// The bridge's field in the fake: 0.2, -0.05, 0.4 G (128, -32, 256 mV at 0.64 V/G) on top of
// Vos = 30, -20, 50 mV, around the 1.024 V reference: whole millivolts, so the expected values
// are exact at the ads1015's 1 mV per LSB.
TEST(BridgeSensorPort, SetResetCancelsTheBridgeOffsetAndGivesTheField) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  const NodeConfig config = config_at(tree);
  FakeBridgeStrap strap(tree, 0, config.bridge);
  SimClock clock(kNsPerSecond);
  BridgeSensorPort port(config, clock, strap);
  ASSERT_TRUE(port.open("ads1015", tilt())) << port.error();
  Chain chain(config, port, clock);
  SensorSample s;
  for (int i = 0; i < 5; ++i) s = chain.frame();
  EXPECT_EQ(s.flags & (flag::kStrapFault | flag::kAdcFault | flag::kMagOutOfRange | flag::kMagSaturated), 0u);
  expect_near(s.mag_G, Eigen::Vector3d(0.2, -0.05, 0.4), 1e-9);
  expect_near(chain.sequencer.tracked_offset_mG(), Eigen::Vector3d(30.0 / 0.64, -20.0 / 0.64, 50.0 / 0.64), 1e-6);
  EXPECT_EQ(chain.sequencer.counters().cycle_count, 5u);
  EXPECT_GE(strap.set_pulses, 5);
  EXPECT_EQ(strap.reset_pulses, 5);
  // Without set/reset the offset would be in the field: the SET conversion alone reads H + Vos.
  expect_near(port.last_volts(), Eigen::Vector3d(1.024 + 0.03 - 0.128, 1.024 - 0.02 + 0.032, 1.024 + 0.05 - 0.256),
              1e-12);  // the last conversion was the RESET one
}

TEST(BridgeSensorPort, EachBodyAxisReadsItsConfiguredChannel) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  NodeConfig config = config_at(tree);
  config.bridge.x_channel = "voltage2";
  config.bridge.y_channel = "voltage0-voltage1";
  config.bridge.z_channel = "voltage3";
  FakeBridgeStrap strap(tree, 0, config.bridge);
  SimClock clock(kNsPerSecond);
  BridgeSensorPort port(config, clock, strap);
  ASSERT_TRUE(port.open("ads1015", tilt())) << port.error();
  // Nothing on the channels the config does not name.
  tree.set(0, "in_voltage0_raw", "2047");
  tree.set(0, "in_voltage1_raw", "-2048");
  Chain chain(config, port, clock);
  SensorSample s;
  for (int i = 0; i < 3; ++i) s = chain.frame();
  expect_near(s.mag_G, Eigen::Vector3d(0.2, -0.05, 0.4), 1e-9);
  EXPECT_EQ(port.describe()[1].find("in_voltage0-voltage1_raw") != std::string::npos, true) << port.describe()[1];
}

TEST(BridgeSensorPort, PerAxisSensitivitySignAndScaleTurnVoltsIntoTheMagCounts) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  // A generic ADC: one shared scale (0.5 mV per LSB) and a per-channel offset in LSB.
  tree.add_device(0, "adc", "0-0068");
  tree.set(0, "in_voltage_scale", "0.5");
  tree.set(0, "in_voltage0_offset", "100");
  tree.set(0, "in_voltage0_raw", "2048");  // (2048 + 100) x 0.5 mV = 1.074 V
  tree.set(0, "in_voltage1_raw", "1948");  // 0.974 V
  tree.set(0, "in_voltage2_raw", "2048");  // 1.024 V: zero field
  tree.add_mpu6050(1, "0-0069");
  NodeConfig config = config_at(tree);
  config.bridge.sensitivity_V_per_G = {0.5, -0.25, 0.64};  // y wired the other way round
  config.bridge.offset_V = {1.024, 1.024, 1.024};
  FakeBridgeStrap unused(tree, 0, config.bridge);
  SimClock clock(kNsPerSecond);
  BridgeSensorPort port(config, clock, unused);
  ASSERT_TRUE(port.open("adc", tilt())) << port.error();
  AdcFrame frame;
  ASSERT_TRUE(port.read_adc(frame));
  expect_near(port.last_volts(), Eigen::Vector3d(1.074, 0.974, 1.024), 1e-12);
  const double counts_per_G = mag_counts_per_gauss(config.mag);  // 2560 at the defaults
  EXPECT_EQ(frame.mag_counts[0], std::lround(0.05 / 0.5 * counts_per_G));    // +0.1 G
  EXPECT_EQ(frame.mag_counts[1], std::lround(-0.05 / -0.25 * counts_per_G)); // +0.2 G
  EXPECT_EQ(frame.mag_counts[2], 0);
}

TEST(BridgeSensorPort, AccelerometerAndGyroComeFromIioInTheBodyFrame) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  tree.set_raw(1, "anglvel", 0, 0, 1000);  // 0.133 rad/s about Z up: a left turn, r < 0 in FRD
  NodeConfig config = config_at(tree);
  config.gyro.present = true;
  FakeBridgeStrap strap(tree, 0, config.bridge);
  SimClock clock(kNsPerSecond);
  BridgeSensorPort port(config, clock, strap);
  ASSERT_TRUE(port.open("ads1015", tilt("mpu6050", "mpu6050"))) << port.error();
  EXPECT_TRUE(port.has_gyro());
  AdcFrame frame;
  ASSERT_TRUE(port.read_adc(frame));
  SampleQueue unused_out;
  SensorAcquisition acquisition(config.mag, config.acc, config.temp, config.attitude, nullptr, nullptr, unused_out,
                                nullptr, config.gyro);
  const Eigen::Vector3d acc = acquisition.acc_g(frame);
  expect_near(acc, Eigen::Vector3d(0, 0, -16399 * 0.000598 / 9.80665), 1e-4);
  EXPECT_NEAR(acquisition.gyro_dps(frame).z(), -1000 * 0.000133090 * 180 / M_PI, 0.01);
  EXPECT_NEAR(acquisition.temp_C(frame.temp_counts), config.mag.reference_temp_C, 1e-9);
}

TEST(BridgeSensorPort, BridgeBeyondFullScaleIsHeldAtTheRailSoAcquisitionFlagsSaturation) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  const NodeConfig config = config_at(tree);
  FakeBridgeStrap strap(tree, 0, config.bridge);
  strap.field_G = Eigen::Vector3d(0.95, 0.0, 0.2);  // 0.608 V + 30 mV: beyond the +/-0.512 V of [mag]
  SimClock clock(kNsPerSecond);
  BridgeSensorPort port(config, clock, strap);
  ASSERT_TRUE(port.open("ads1015", tilt())) << port.error();
  Chain chain(config, port, clock);
  SensorSample s;
  for (int i = 0; i < 3; ++i) s = chain.frame();
  EXPECT_NE(s.flags & flag::kMagSaturated, 0u);
  EXPECT_GT(port.counters().clamped, 0u);
}

TEST(BridgeSensorPort, StrapFaultIsTheSequencersStrapFault) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  const NodeConfig config = config_at(tree);
  FakeBridgeStrap strap(tree, 0, config.bridge);
  SimClock clock(kNsPerSecond);
  BridgeSensorPort port(config, clock, strap);
  ASSERT_TRUE(port.open("ads1015", tilt())) << port.error();
  Chain chain(config, port, clock);
  chain.frame();
  strap.fail = true;
  const SensorSample s = chain.frame();
  EXPECT_NE(s.flags & flag::kStrapFault, 0u);
  EXPECT_GE(chain.sequencer.counters().strap_fault_count, 1u);
}

TEST(BridgeSensorPort, AdcVanishingMidRunIsAnAdcFaultCountedAndReopenedWhenBack) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  const NodeConfig config = config_at(tree);  // iio.reopen_period_s = 1
  FakeBridgeStrap strap(tree, 0, config.bridge);
  SimClock clock(kNsPerSecond);
  BridgeSensorPort port(config, clock, strap);
  ASSERT_TRUE(port.open("ads1015", tilt())) << port.error();
  Chain chain(config, port, clock);
  for (int i = 0; i < 5; ++i) chain.frame();
  tree.remove_device(0);
  SensorSample s = chain.frame();
  EXPECT_NE(s.flags & flag::kAdcFault, 0u) << "invalid in the very next frame";
  EXPECT_EQ(port.counters().adc_lost, 1u);
  for (int i = 0; i < 150; ++i) s = chain.frame();  // 1.5 s: past one reopen period
  EXPECT_NE(s.flags & flag::kAdcFault, 0u) << "and while it stays away";
  EXPECT_GE(port.counters().adc_reopen_attempts, 1u);
  add_ads1015(tree, 0);
  for (int i = 0; i < 120; ++i) s = chain.frame();
  EXPECT_EQ(port.counters().adc_reopened, 1u);
  EXPECT_EQ(s.flags & (flag::kAdcFault | flag::kStrapFault), 0u);
  expect_near(s.mag_G, Eigen::Vector3d(0.2, -0.05, 0.4), 1e-9);
}

TEST(BridgeSensorPort, AdcBackUnderAnotherNumberIsFoundAgainByItsSelector) {
  // Unbound, and bound again as iio:device4 (another device took the number meanwhile): the ADC
  // is looked for as the user named it (`ads1015@0-0048`), not at iio:device0.
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  add_ads1015(tree, 2, "1-0048");  // another ADC of that name on another bus: not ours
  const NodeConfig config = config_at(tree);  // iio.reopen_period_s = 1
  FakeBridgeStrap strap(tree, 0, config.bridge);
  SimClock clock(kNsPerSecond);
  BridgeSensorPort port(config, clock, strap);
  ASSERT_TRUE(port.open("ads1015@0-0048", tilt())) << port.error();
  Chain chain(config, port, clock);
  for (int i = 0; i < 5; ++i) chain.frame();
  tree.remove_device(0);
  EXPECT_NE(chain.frame().flags & flag::kAdcFault, 0u);
  for (int i = 0; i < 50; ++i) chain.frame();
  add_ads1015(tree, 4, "0-0048");
  strap.drive_adc(4);
  SensorSample s;
  for (int i = 0; i < 200; ++i) s = chain.frame();
  EXPECT_EQ(port.counters().adc_reopened, 1u);
  EXPECT_EQ(port.counters().adc_renumbered, 1u);
  EXPECT_STREQ(port.adc_device(), "iio:device4");
  EXPECT_EQ(s.flags & (flag::kAdcFault | flag::kStrapFault), 0u);
  expect_near(s.mag_G, Eigen::Vector3d(0.2, -0.05, 0.4), 1e-9);
}

TEST(BridgeSensorPort, MissingAdcNamesItAndListsTheDevicesPresent) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_mpu6050(1);
  const NodeConfig config = config_at(tree);
  FakeBridgeStrap strap(tree, 0, config.bridge);
  SimClock clock;
  BridgeSensorPort port(config, clock, strap);
  EXPECT_FALSE(port.open("ads1015", tilt()));
  EXPECT_THAT(port.error(), HasSubstr("ADC"));
  EXPECT_THAT(port.error(), HasSubstr("'ads1015'"));
  EXPECT_THAT(port.error(), HasSubstr("mpu6050 (0-0068)"));
}

TEST(BridgeSensorPort, AStuckCheckOnTheConstantTemperatureIsRefusedNamingTheKey) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  NodeConfig config = config_at(tree);
  config.temp.stuck_count = 10;
  FakeBridgeStrap strap(tree, 0, config.bridge);
  SimClock clock;
  BridgeSensorPort port(config, clock, strap);
  EXPECT_FALSE(port.open("ads1015", tilt()));
  EXPECT_THAT(port.error(), HasSubstr("'temp.stuck_count' must be 0"));
}

TEST(BridgeSensorPort, MissingChannelNamesTheKey) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  NodeConfig config = config_at(tree);
  config.bridge.z_channel = "voltage7";
  FakeBridgeStrap strap(tree, 0, config.bridge);
  SimClock clock;
  BridgeSensorPort port(config, clock, strap);
  EXPECT_FALSE(port.open("ads1015", tilt()));
  EXPECT_THAT(port.error(), HasSubstr("no channel voltage7"));
  EXPECT_THAT(port.error(), HasSubstr("bridge.z_channel"));
}

TEST(BridgeSensorPort, MissingOrImplausibleAccelerometerIsAStartUpError) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  const NodeConfig config = config_at(tree);
  FakeBridgeStrap strap(tree, 0, config.bridge);
  SimClock clock;
  BridgeSensorPort port(config, clock, strap);
  EXPECT_FALSE(port.open("ads1015", tilt()));
  EXPECT_THAT(port.error(), HasSubstr("ACC: no IIO device 'mpu6050'"));
  tree.add_mpu6050(1);
  tree.set_raw(1, "accel", 0, 0, 0);
  BridgeSensorPort again(config, clock, strap);
  EXPECT_FALSE(again.open("ads1015", tilt()));
  EXPECT_THAT(again.error(), HasSubstr("|f| = 0 g"));
}

TEST(BridgeCommands, RunWithAMissingAdcExitsTwoNamingItAndListingTheDevicesPresent) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_mpu6050(1);
  std::string out;
  const int status = run_strapdown("run --sysfs-root " + tree.root() +
                                       " --sensors 'bridge:ads1015,gpiochip0:3;iio:mpu6050' --duration 1", &out);
  EXPECT_EQ(status, 2) << out;
  EXPECT_THAT(out, HasSubstr("ADC: no IIO device 'ads1015'"));
  EXPECT_THAT(out, HasSubstr("mpu6050 (0-0068)"));
}

// The host has no GPIO chip: libgpiod itself (not a fake) finds none.
TEST(BridgeCommands, RunWithAStrapChipThatCannotBeOpenedExitsTwoNamingChipAndLine) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  std::string out;
  const int status = run_strapdown("run --sysfs-root " + tree.root() +
                                       " --sensors 'bridge:ads1015,gpiochip-strapdown-none:3;iio:mpu6050' --duration 1",
                                   &out);
  EXPECT_EQ(status, 2) << out;
  EXPECT_THAT(out, HasSubstr("strap: no GPIO chip 'gpiochip-strapdown-none' for the strap's line 3"));
  EXPECT_THAT(out, HasSubstr("chips present:"));
}

TEST(BridgeCommands, BridgeSourceAndKeysComeFromTheConfigToo) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_mpu6050(1);
  const std::string config = dir.file("bridge.toml");
  std::ofstream(config) << "[sensors]\nsource = \"bridge:\"\n[bridge]\nadc = \"ads1115\"\nacc = \"mpu6050\"\n"
                        << "[iio]\nsysfs_root = \"" << tree.root() << "\"\n";
  std::string out;
  const int status = run_strapdown("run --config " + config + " --duration 1", &out);
  EXPECT_EQ(status, 2) << out;
  EXPECT_THAT(out, HasSubstr("ADC: no IIO device 'ads1115'"));
}

TEST(BridgeCommands, IioListShowsAnAdcsVoltageChannelsAndThatItCanBeTheBridgeAdc) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.set(0, "in_voltage2_scale", "0.5");
  tree.add_mpu6050(1);
  std::string out;
  EXPECT_EQ(run_strapdown("iio list --sysfs-root " + tree.root(), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("voltage channels: voltage0 (1 mV/LSB) voltage0-voltage1 (1 mV/LSB)"));
  EXPECT_THAT(out, HasSubstr("voltage2 (0.5 mV/LSB)"));
  EXPECT_THAT(out, HasSubstr("usable as: bridge ADC\n"));
  EXPECT_THAT(out, HasSubstr("usable as: ACC, GYRO\n")) << "no voltage channels, no bridge ADC";
}

// `strapdown record --sensors bridge:`: the node's sequencer and acquisition (topology/sensor_chain)
// between the port and the file, as the record command wires them. The strap here is the fake
// one (the host has no GPIO chip), so the chain is driven in the process; the command line's own
// refusals are checked through the binary below.
TEST(BridgeRecording, RecordedFieldIsOffsetCancelledInTheReplayContractAndALostAdcIsNaN) {
  constexpr std::size_t kFrames = 400, kLostAt = 300;  // 4 s at 100 Hz; the ADC unbound at 3 s
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_ads1015(tree, 0);
  tree.add_mpu6050(1);
  NodeConfig config = config_at(tree);
  FakeBridgeStrap strap(tree, 0, config.bridge);
  SimClock clock(kNsPerSecond);
  BridgeSensorPort port(config, clock, strap);
  ASSERT_TRUE(port.open("ads1015", tilt("mpu6050", "mpu6050"))) << port.error();
  config.gyro.present = port.has_gyro();
  SensorChain chain(config, port, clock);
  const std::string file = dir.file("sensors.csv");
  std::FILE* out = std::fopen(file.c_str(), "w");
  ASSERT_NE(out, nullptr);
  {
    SensorsCsvWriter writer(out, port.has_gyro());
    const TimeNs start_ns = clock.now_ns();
    for (std::uint64_t i = 0; i < kFrames; ++i) {
      if (i == kLostAt) tree.remove_device(0);
      const TimeNs frame_ns = start_ns + static_cast<TimeNs>(i) * 10 * kNsPerMs;
      clock.sleep_until_ns(frame_ns);
      SensorSample s;
      ASSERT_TRUE(chain.step_for_recording(FrameContext{i, frame_ns, 0.01}, s));
      s.time_ns -= start_ns;
      writer.write(s);
    }
  }
  std::fclose(out);
  const std::vector<strapdown::testing::Row> rows = strapdown::testing::read_csv(file);
  ASSERT_EQ(rows.size(), kFrames);
  ASSERT_TRUE(rows[0].count("gyro_z_dps")) << "gyro columns with a gyro, as iio: records them";
  // Each bridge's own offset (30, -20, 50 mV: about 47, 31, 78 mG) is gone: the field alone.
  for (std::size_t i = 0; i < kLostAt; ++i) {
    EXPECT_NEAR(rows[i].at("mag_x_G"), 0.2, 1e-9) << i;
    EXPECT_NEAR(rows[i].at("mag_y_G"), -0.05, 1e-9) << i;
    EXPECT_NEAR(rows[i].at("mag_z_G"), 0.4, 1e-9) << i;
    EXPECT_NEAR(rows[i].at("acc_z_g"), -1.0, 1e-3) << i;
    EXPECT_EQ(static_cast<FlagWord>(rows[i].at("flags")) & flag::kMagFaults, 0u) << i;
  }
  EXPECT_EQ(chain.sequencer().counters().cycle_count, kLostAt);
  // The ADC gone: no value, not the last one repeated (a replay would take it for new).
  for (std::size_t i = kLostAt; i < kFrames; ++i) {
    EXPECT_TRUE(std::isnan(rows[i].at("mag_x_G"))) << i;
    EXPECT_TRUE(std::isnan(rows[i].at("acc_z_g"))) << i;
    EXPECT_TRUE(std::isnan(rows[i].at("gyro_z_dps"))) << i;
    EXPECT_NE(static_cast<FlagWord>(rows[i].at("flags")) & flag::kAdcFault, 0u) << i;
  }
  EXPECT_NEAR(rows[kFrames - 1].at("time_s") - rows[0].at("time_s"), (kFrames - 1) * 0.01, 2e-3);
  std::string replay_out;
  // The fake field holds still: the replay's stuck checks off, as in config_at().
  std::ofstream(dir.file("replay.toml")) << "[mag]\nstuck_count = 0\n[acc]\nstuck_count = 0\n[gyro]\nstuck_count = 0\n";
  ASSERT_EQ(run_strapdown("replay --config " + dir.file("replay.toml") + " --input " + file + " --output " +
                              dir.file("solution.csv"),
                          &replay_out),
            0)
      << replay_out;
  const std::vector<strapdown::testing::Row> solution = strapdown::testing::read_csv(dir.file("solution.csv"));
  ASSERT_EQ(solution.size(), kFrames);
  EXPECT_EQ(solution[kLostAt - 1].at("heading_valid"), 1.0)
      << "a level node in a steady field: a defended heading; flags " << solution[kLostAt - 1].at("flags");
  for (std::size_t i = kLostAt; i < kFrames; ++i) {
    EXPECT_EQ(solution[i].at("heading_valid"), 0.0) << "none without the ADC " << i;
  }
}

TEST(BridgeCommands, RecordWithAMissingAdcOrAStrapThatCannotBeOpenedExitsTwoWritingNothing) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_mpu6050(1);
  std::string out;
  EXPECT_EQ(run_strapdown("record --sysfs-root " + tree.root() +
                              " --sensors 'bridge:ads1015,gpiochip0:3;iio:mpu6050' --duration 1 --output " +
                              dir.file("s.csv"),
                          &out),
            2)
      << out;
  EXPECT_THAT(out, HasSubstr("strapdown record: ADC: no IIO device 'ads1015'"));
  add_ads1015(tree, 0);
  EXPECT_EQ(run_strapdown("record --sysfs-root " + tree.root() +
                              " --sensors 'bridge:ads1015,gpiochip-strapdown-none:3;iio:mpu6050' --duration 1 "
                              "--output " + dir.file("s.csv"),
                          &out),
            2)
      << out;
  EXPECT_THAT(out, HasSubstr("strapdown record: strap: no GPIO chip 'gpiochip-strapdown-none'"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("s.csv")));
}
