// IIO sensors on a fake sysfs tree (tests/support/fake_iio_tree.hpp): discovery, units, frames,
// quirks, start-up errors, faults at run time, and the `iio list` / `record` / `run` commands.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

#include "components/sensor_acquisition/sensor_acquisition.hpp"
#include "interfaces/flags.hpp"
#include "platform/linux/iio_sensor_port/iio_sensor_port.hpp"
#include "platform/sim/sim_clock.hpp"
#include "tests/support/csv_table.hpp"
#include "tests/support/fake_iio_tree.hpp"

using namespace strapdown;
using strapdown::testing::FakeIioTree;
using strapdown::testing::run_strapdown;
using strapdown::testing::TempDir;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

NodeConfig config_at(const FakeIioTree& tree) {
  NodeConfig config;
  config.iio.sysfs_root = tree.root();
  return config;
}

IioSensorsSpec spec(const std::string& mag, const std::string& acc, const std::string& gyro = "") {
  return IioSensorsSpec{mag, acc, gyro};
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void expect_near(const Eigen::Vector3d& v, double x, double y, double z, double tolerance = 1e-9) {
  EXPECT_NEAR(v.x(), x, tolerance);
  EXPECT_NEAR(v.y(), y, tolerance);
  EXPECT_NEAR(v.z(), z, tolerance);
}

// A magnetometer without quirks: 1 mG per LSB.
void add_plain_magnetometer(FakeIioTree& tree, int n, const std::string& name = "mmc35240",
                            const std::string& address = "0-0030") {
  tree.add_device(n, name, address);
  tree.set(n, "in_magn_scale", "0.001");
  tree.set_raw(n, "magn", 200, -100, 400);  // (0.2, -0.1, 0.4) G in the chip's frame
}

}  // namespace

TEST(IioSensorPort, FindsADeviceByItsNameAttribute) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  std::string error;
  const std::vector<IioDeviceInfo> devices = list_iio_devices(tree.root(), error);
  ASSERT_EQ(devices.size(), 2u) << error;
  const auto found = find_iio_device(devices, "mpu6050", error);
  ASSERT_TRUE(found) << error;
  EXPECT_EQ(found->id, "iio:device1");
  EXPECT_EQ(found->bus_address, "0-0068");
}

TEST(IioSensorPort, SeveralChipsOfOneNameArePickedByBusAddressIdOrPath) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0, "0-001e");
  tree.add_hmc5883l(1, "1-001e");
  std::string error;
  const std::vector<IioDeviceInfo> devices = list_iio_devices(tree.root(), error);
  EXPECT_FALSE(find_iio_device(devices, "hmc5883l", error));
  EXPECT_THAT(error, HasSubstr("ambiguous"));
  EXPECT_THAT(error, HasSubstr("iio:device0 at 0-001e"));
  EXPECT_THAT(error, HasSubstr("iio:device1 at 1-001e"));
  EXPECT_EQ(find_iio_device(devices, "hmc5883l@1-001e", error)->id, "iio:device1");
  EXPECT_EQ(find_iio_device(devices, "iio:device0", error)->id, "iio:device0");
  // Its place on the bus (links followed), or its link under bus/iio/devices.
  EXPECT_EQ(find_iio_device(devices, tree.folder(1), error)->id, "iio:device1");
  EXPECT_EQ(find_iio_device(devices, tree.link(0) + "/", error)->id, "iio:device0");
}

TEST(IioSensorPort, MissingDeviceNamesItAndListsTheDevicesPresent) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_mpu6050(0);
  SimClock clock;
  IioSensorPort port(config_at(tree), clock);
  EXPECT_FALSE(port.open(spec("hmc5883l", "mpu6050")));
  EXPECT_THAT(port.error(), HasSubstr("MAG: no IIO device 'hmc5883l'"));
  EXPECT_THAT(port.error(), HasSubstr("devices present: iio:device0 mpu6050 (0-0068)"));
}

TEST(IioSensorPort, IdentityMatricesGiveFrdAsYXMinusZ) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_plain_magnetometer(tree, 0);
  tree.add_mpu6050(1);
  tree.set_raw(1, "anglvel", 0, 0, 751);  // 0.1 rad/s about Z up: turning left
  SimClock clock(5 * kNsPerSecond);
  IioSensorPort port(config_at(tree), clock);
  ASSERT_TRUE(port.open(spec("mmc35240", "mpu6050", "mpu6050"))) << port.error();
  SensorSample s;
  ASSERT_TRUE(port.read(s));
  EXPECT_EQ(s.time_ns, 5 * kNsPerSecond);
  // Chip (0.2, -0.1, 0.4) G with X right, Y forward, Z up -> body (forward, right, down).
  expect_near(s.mag_G, -0.1, 0.2, -0.4);
  // Level at rest: 1 g up in the IIO frame is (0, 0, -1) g in FRD.
  expect_near(s.acc_g, 0.0, 0.0, -1.0, 1e-5);
  // Counter-clockwise about up is a left turn: negative yaw rate r about FRD z (down).
  ASSERT_TRUE(s.gyro_present);
  expect_near(s.gyro_dps, 0.0, 0.0, -751 * 0.000133090 * 180.0 / M_PI);
}

TEST(IioSensorPort, MountMatrixThenConfigRotationWorkedExample) {
  // docs/hardware.md's worked example. Chip reading v = (0.2, -0.1, 0.4) G.
  // Mount matrix M (the chip turned 90 deg about Z): M v = (0.1, 0.2, 0.4).
  // Board rotation R (the board turned 180 deg about Z, facing aft): R M v = (-0.1, -0.2, 0.4).
  // Body FRD = (Y, X, -Z) = (-0.2, -0.1, -0.4).
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_plain_magnetometer(tree, 0);
  tree.set(0, "in_mount_matrix", "0, -1, 0; 1, 0, 0; 0, 0, 1");
  tree.add_mpu6050(1);
  SimClock clock;
  {
    IioSensorPort port(config_at(tree), clock);
    ASSERT_TRUE(port.open(spec("mmc35240", "mpu6050"))) << port.error();
    SensorSample s;
    port.read(s);
    expect_near(s.mag_G, 0.2, 0.1, -0.4);  // mount matrix alone
  }
  NodeConfig config = config_at(tree);
  config.iio.mag_rotation = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
  IioSensorPort port(config, clock);
  ASSERT_TRUE(port.open(spec("mmc35240", "mpu6050"))) << port.error();
  SensorSample s;
  port.read(s);
  expect_near(s.mag_G, -0.2, -0.1, -0.4);
}

TEST(IioSensorPort, PerDeviceMountMatrixNamesDifferByDriver) {
  // inv_mpu6050 has in_accel_mount_matrix (not in_mount_matrix; in_accel_matrix is something else).
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_plain_magnetometer(tree, 0);
  tree.add_mpu6050(1);
  tree.set(1, "in_accel_mount_matrix", "-1, 0, 0; 0, -1, 0; 0, 0, 1");
  tree.set_raw(1, "accel", 0, 8199, 14202);  // 30 deg nose up: 0.5 g forward, 0.866 g up
  SimClock clock;
  IioSensorPort port(config_at(tree), clock);
  ASSERT_TRUE(port.open(spec("mmc35240", "mpu6050"))) << port.error();
  SensorSample s;
  port.read(s);
  // The chip sits turned 180 deg: its +Y reads aft, so the mount matrix makes it -0.5 g forward.
  expect_near(s.acc_g, -0.5, 0.0, -0.866, 1e-3);
}

TEST(IioSensorPort, ScaleAndOffsetAreAppliedAsRawPlusOffsetTimesScale) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_device(0, "testmag", "0-000c");
  tree.set(0, "in_magn_x_scale", "0.002");  // a per-axis scale wins over the shared one
  tree.set(0, "in_magn_scale", "0.001");
  tree.set(0, "in_magn_offset", "-100");
  tree.set_raw(0, "magn", 100, 300, -300);  // ((100-100) 0.002, (300-100) 0.001, (-300-100) 0.001)
  tree.add_mpu6050(1);
  SimClock clock;
  IioSensorPort port(config_at(tree), clock);
  ASSERT_TRUE(port.open(spec("testmag", "mpu6050"))) << port.error();
  SensorSample s;
  port.read(s);
  expect_near(s.mag_G, 0.2, 0.0, 0.4);
}

TEST(IioSensorPort, Hmc5843FamilyScaleIsCorrectedByOneHundred) {
  // The driver's 9.174e-6 "G/LSB" is 1/1090 G/LSB / 100; raw 545 on Y is 0.5 G forward.
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  SimClock clock;
  IioSensorPort port(config_at(tree), clock);
  ASSERT_TRUE(port.open(spec("hmc5883l", "mpu6050"))) << port.error();
  SensorSample s;
  port.read(s);
  expect_near(s.mag_G, 545 * 9.174e-4, 0.0, 436 * 9.174e-4, 1e-12);
  EXPECT_TRUE(iio_magn_scale_is_centigauss_quirk("hmc5983"));
  EXPECT_FALSE(iio_magn_scale_is_centigauss_quirk("mmc35240"));
}

TEST(IioSensorPort, ImplausibleFieldAfterScalingIsAStartUpError) {
  // The same registers and scale under a driver the node knows no quirk for: 5 mG, not the Earth's.
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.set(0, "name", "ak8975");
  tree.add_mpu6050(1);
  SimClock clock;
  IioSensorPort port(config_at(tree), clock);
  EXPECT_FALSE(port.open(spec("ak8975", "mpu6050")));
  EXPECT_THAT(port.error(), HasSubstr("MAG iio:device0 (ak8975) reads |B| = 0.00"));
  EXPECT_THAT(port.error(), HasSubstr("not the Earth's field"));
}

TEST(IioSensorPort, ImplausibleGravityAfterScalingIsAStartUpError) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  tree.set(1, "in_accel_scale", "0.0000598");  // 0.1 g at rest
  SimClock clock;
  IioSensorPort port(config_at(tree), clock);
  EXPECT_FALSE(port.open(spec("hmc5883l", "mpu6050")));
  EXPECT_THAT(port.error(), HasSubstr("ACC iio:device1 (mpu6050) reads |f| = 0.09999"));
}

TEST(IioSensorPort, DeviceWithoutTheChannelsOfItsRoleIsRefused) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  SimClock clock;
  IioSensorPort port(config_at(tree), clock);
  EXPECT_FALSE(port.open(spec("hmc5883l", "mpu6050", "hmc5883l")));
  EXPECT_THAT(port.error(), HasSubstr("GYRO: iio:device0 (hmc5883l) has no anglvel channels"));
}

TEST(IioSensorPort, OneDeviceAsAccAndGyroNeedsOneRotation) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  NodeConfig config = config_at(tree);
  config.iio.gyro_rotation = {0, 1, 0, -1, 0, 0, 0, 0, 1};
  SimClock clock;
  IioSensorPort port(config, clock);
  EXPECT_FALSE(port.open(spec("hmc5883l", "mpu6050", "mpu6050")));
  EXPECT_THAT(port.error(), HasSubstr("'iio.acc_rotation' and 'iio.gyro_rotation' must be the same"));
}

TEST(IioSensorPort, ConfigRotationThatIsNoRotationIsAConfigErrorNamingTheKey) {
  const ConfigResult mirror = parse_config("[iio]\nmag_rotation = [-1, 0, 0, 0, 1, 0, 0, 0, 1]\n", "test");
  ASSERT_FALSE(mirror.config);
  EXPECT_THAT(mirror.errors.at(0), HasSubstr("key 'iio.mag_rotation' is not a rotation: its determinant is -1"));
  const ConfigResult sheared = parse_config("[iio]\nacc_rotation = [1, 0.1, 0, 0, 1, 0, 0, 0, 1]\n", "test");
  ASSERT_FALSE(sheared.config);
  EXPECT_THAT(sheared.errors.at(0), HasSubstr("key 'iio.acc_rotation' is not a rotation: its rows are not orthonormal"));
  // 30 deg about X written with three digits: 0.866^2 + 0.5^2 is 4e-5 short of 1.
  const ConfigResult rounded = parse_config("[iio]\ngyro_rotation = [1, 0, 0, 0, 0.866, -0.5, 0, 0.5, 0.866]\n", "t");
  ASSERT_FALSE(rounded.config);
  EXPECT_THAT(rounded.errors.at(0), HasSubstr("key 'iio.gyro_rotation' is not a rotation"));
  const ConfigResult exact = parse_config("[iio]\ngyro_rotation = [1, 0, 0, 0, 0.8660254, -0.5, 0, 0.5, 0.8660254]\n", "t");
  EXPECT_TRUE(exact.config) << (exact.errors.empty() ? "" : exact.errors[0]);
}

TEST(IioSensorPort, DeviceVanishingMidRunIsInvalidNextFrameCountedAndReopenedWhenBack) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  NodeConfig config = config_at(tree);
  config.iio.reopen_period_s = 1.0;
  SimClock clock;
  IioSensorPort port(config, clock);
  ASSERT_TRUE(port.open(spec("hmc5883l", "mpu6050"))) << port.error();
  SampleQueue out;
  SensorAcquisition acquisition(config.mag, config.acc, config.temp, config.attitude, nullptr, &port, out);
  auto frame = [&](std::uint64_t i) {
    clock.set_ns(static_cast<TimeNs>(i) * 10 * kNsPerMs);
    acquisition.run(FrameContext{i, clock.now_ns(), 0.01});
    SensorSample s;
    EXPECT_TRUE(out.pop_latest(s));
    return s;
  };
  EXPECT_EQ(frame(0).flags & flag::kMagFaults, 0u);
  tree.remove_device(0);  // unbound: the kept-open files read nothing
  const SensorSample lost = frame(1);
  EXPECT_NE(lost.flags & flag::kMagNotFinite, 0u) << "the very next frame is flagged";
  EXPECT_NE(lost.flags & flag::kHeadingInvalidating, 0u);
  EXPECT_EQ(lost.flags & flag::kAccFaults, 0u) << "the accelerometer is still fine";
  EXPECT_FALSE(port.sensor_ok(IioSensorPort::Role::kMag));
  EXPECT_EQ(port.counters().devices_lost, 1u);
  for (std::uint64_t i = 2; i < 150; ++i) EXPECT_NE(frame(i).flags & flag::kMagNotFinite, 0u);
  EXPECT_EQ(port.counters().reopen_attempts, 1u) << "once a second, not every frame";
  tree.add_hmc5883l(0);  // bound again, at the same place
  tree.set_raw(0, "magn", 10, 545, -436);
  std::uint64_t back = 0;
  for (std::uint64_t i = 150; i < 400 && back == 0; ++i) {
    if ((frame(i).flags & flag::kMagNotFinite) == 0) back = i;
  }
  // Lost at frame 1 (10 ms); attempts at 1.01 s (still gone) and 2.01 s (back).
  EXPECT_EQ(back, 201u) << "reopened at the second attempt, 2 s after the loss";
  EXPECT_EQ(port.counters().reopened, 1u);
  EXPECT_EQ(port.counters().reopen_attempts, 2u);
  EXPECT_EQ(port.counters().read_errors, 200u) << "every frame without the magnetometer counted";
  EXPECT_TRUE(port.sensor_ok(IioSensorPort::Role::kMag));
}

namespace {

// The magnetometer lost at frame 1 and bound again as `back_as` (another number); frames of 10 ms,
// reopen period 1 s. Returns the first frame whose field is valid again (0: never).
std::uint64_t frames_until_mag_valid_again(FakeIioTree& tree, IioSensorPort& port, SimClock& clock, int back_as,
                                           const std::string& address = "0-001e") {
  auto frame = [&](std::uint64_t i) {
    clock.set_ns(static_cast<TimeNs>(i) * 10 * kNsPerMs);
    SensorSample s;
    port.read(s);
    return s;
  };
  EXPECT_TRUE(frame(0).mag_G.allFinite());
  tree.remove_device(0);
  EXPECT_FALSE(frame(1).mag_G.allFinite()) << "the very next frame has no field";
  for (std::uint64_t i = 2; i < 150; ++i) frame(i);
  tree.add_hmc5883l(back_as, address);
  for (std::uint64_t i = 150; i < 400; ++i) {
    if (frame(i).mag_G.allFinite()) return i;
  }
  return 0;
}

}  // namespace

TEST(IioSensorPort, DeviceBackUnderAnotherNumberIsFoundAgainByItsName) {
  // Unbound, and bound again after another device took iio:device0 meanwhile: the kernel gives
  // the magnetometer iio:device2. The node looks for `hmc5883l`, not for iio:device0.
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  NodeConfig config = config_at(tree);
  config.iio.reopen_period_s = 1.0;
  SimClock clock;
  IioSensorPort port(config, clock);
  ASSERT_TRUE(port.open(spec("hmc5883l", "mpu6050"))) << port.error();
  EXPECT_STREQ(port.current_device(IioSensorPort::Role::kMag), "iio:device0");
  EXPECT_EQ(frames_until_mag_valid_again(tree, port, clock, 2), 201u) << "the second attempt finds it";
  EXPECT_EQ(port.counters().devices_lost, 1u);
  EXPECT_EQ(port.counters().reopen_attempts, 2u);
  EXPECT_EQ(port.counters().reopened, 1u);
  EXPECT_EQ(port.counters().renumbered, 1u);
  EXPECT_STREQ(port.current_device(IioSensorPort::Role::kMag), "iio:device2");
  // The readings are the new device's: a change of its registers shows in the next frame.
  tree.set_raw(2, "magn", 0, 0, -545);  // 0.5 G down along the chip's Z (up): +0.5 G on FRD z
  SensorSample s;
  port.read(s);
  expect_near(s.mag_G, 0.0, 0.0, 545 * 9.174e-4, 1e-12);
  EXPECT_TRUE(s.acc_g.allFinite());
}

TEST(IioSensorPort, DeviceBackUnderAnotherNumberIsFoundAgainAtItsBusPlaceOrPath) {
  for (const std::string& how : {std::string("name@place"), std::string("path")}) {
    SCOPED_TRACE(how);
    TempDir dir;
    FakeIioTree tree(dir.file("sys"));
    tree.add_hmc5883l(0, "0-001e");
    tree.add_mpu6050(1);
    tree.add_hmc5883l(3, "1-001e");  // a second chip of the name on another bus
    NodeConfig config = config_at(tree);
    config.iio.reopen_period_s = 1.0;
    SimClock clock;
    IioSensorPort port(config, clock);
    const std::string selector = how == "path" ? tree.folder(0) : "hmc5883l@0-001e";
    ASSERT_TRUE(port.open(spec(selector, "mpu6050"))) << port.error();
    tree.set_raw(3, "magn", 0, 0, 0);  // the other chip reads nothing useful: a mix-up would show
    EXPECT_EQ(frames_until_mag_valid_again(tree, port, clock, 4, "0-001e"), 201u);
    EXPECT_STREQ(port.current_device(IioSensorPort::Role::kMag), "iio:device4") << "not iio:device3 on bus 1";
    EXPECT_EQ(port.counters().reopened, 1u);
    EXPECT_EQ(port.counters().renumbered, 1u);
  }
}

TEST(IioSensorPort, NameThatComesBackTwiceIsNotGuessedBetween) {
  // Lost, and it comes back together with a second chip of the same name (another bus): which one
  // is ours is not known, so the sensor stays lost (counted attempts) rather than read the wrong
  // chip. Once the stranger is gone, the one left is found.
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0, "0-001e");
  tree.add_mpu6050(1);
  NodeConfig config = config_at(tree);
  config.iio.reopen_period_s = 1.0;
  SimClock clock;
  IioSensorPort port(config, clock);
  ASSERT_TRUE(port.open(spec("hmc5883l", "mpu6050"))) << port.error();
  auto frame = [&](std::uint64_t i) {
    clock.set_ns(static_cast<TimeNs>(i) * 10 * kNsPerMs);
    SensorSample s;
    port.read(s);
    return s;
  };
  frame(0);
  tree.remove_device(0);
  frame(1);
  tree.add_hmc5883l(2, "0-001e");
  tree.add_hmc5883l(3, "1-001e");
  for (std::uint64_t i = 2; i < 400; ++i) EXPECT_FALSE(frame(i).mag_G.allFinite()) << i;
  EXPECT_EQ(port.counters().reopen_attempts, 3u);
  EXPECT_EQ(port.counters().reopened, 0u);
  tree.remove_device(3);
  EXPECT_TRUE(frame(401).mag_G.allFinite()) << "the attempt at 4.01 s: one hmc5883l again";
  EXPECT_STREQ(port.current_device(IioSensorPort::Role::kMag), "iio:device2");
}

TEST(IioSensorPort, SelectorByNumberIsLookedForAtThatNumberOnly) {
  // iio:deviceN is what the user asked for: a chip of that name under another number is not it.
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  NodeConfig config = config_at(tree);
  config.iio.reopen_period_s = 1.0;
  SimClock clock;
  IioSensorPort port(config, clock);
  ASSERT_TRUE(port.open(spec("iio:device0", "mpu6050"))) << port.error();
  EXPECT_EQ(frames_until_mag_valid_again(tree, port, clock, 2), 0u);
  EXPECT_EQ(port.counters().reopened, 0u);
  tree.remove_device(2);
  tree.add_hmc5883l(0);
  SensorSample s;
  clock.set_ns(5 * kNsPerSecond);
  port.read(s);
  EXPECT_TRUE(s.mag_G.allFinite()) << "back at iio:device0";
  EXPECT_EQ(port.counters().renumbered, 0u);
}

TEST(IioSensorPort, ReadErrorInTheLoopIsCountedWithItsErrno) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  SimClock clock;
  IioSensorPort port(config_at(tree), clock);
  ASSERT_TRUE(port.open(spec("hmc5883l", "mpu6050"))) << port.error();
  tree.set(1, "in_accel_y_raw", "garbage");
  SensorSample s;
  port.read(s);
  EXPECT_FALSE(s.acc_g.allFinite());
  EXPECT_TRUE(s.mag_G.allFinite());
  EXPECT_EQ(port.counters().last_errno, EINVAL);
  EXPECT_EQ(port.counters().devices_lost, 1u);
}

TEST(IioSensorPort, PermissionDeniedNamesTheFileAndTheFix) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  tree.open_to_everyone();
  const std::string file = tree.link(0) + "/in_magn_y_raw";
  ASSERT_EQ(::chmod(file.c_str(), 0600), 0);
  for (int n : {0, 1}) {
    for (const auto& entry : std::filesystem::directory_iterator(tree.folder(n))) {
      if (entry.path().filename() != "in_magn_y_raw" || n != 0) ::chmod(entry.path().c_str(), 0644);
    }
  }
  // Root reads everything: the check runs as an unprivileged user in a child process.
  int pipe_fd[2];
  ASSERT_EQ(::pipe(pipe_fd), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_fd[0]);
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(3);
    SimClock clock;
    IioSensorPort port(config_at(tree), clock);
    const bool opened = port.open(spec("hmc5883l", "mpu6050"));
    const std::string& message = port.error();
    if (::write(pipe_fd[1], message.data(), message.size()) < 0) ::_exit(4);
    ::_exit(opened ? 1 : 0);
  }
  ::close(pipe_fd[1]);
  std::string message;
  char buffer[512];
  for (ssize_t n; (n = ::read(pipe_fd[0], buffer, sizeof buffer)) > 0;) message.append(buffer, static_cast<std::size_t>(n));
  ::close(pipe_fd[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "open must fail: " << message;
  EXPECT_THAT(message, HasSubstr("permission denied reading " + file));
  EXPECT_THAT(message, HasSubstr("udev rule of docs/hardware.md"));
}

// The command line, through the binary.

TEST(IioCommands, ListShowsEveryDeviceItsChannelsScalesMountMatrixAndUse) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  tree.set(1, "in_anglvel_mount_matrix", "0, 1, 0; -1, 0, 0; 0, 0, 1");
  tree.add_device(2, "ads1015", "0-0048");
  tree.set(2, "in_voltage0_raw", "12");
  std::string out;
  ASSERT_EQ(run_strapdown("iio list --sysfs-root " + tree.root(), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("iio:device0  hmc5883l  at 0-001e"));
  EXPECT_THAT(out, HasSubstr("magn x, y, z: scale 9.174e-06, 9.174e-06, 9.174e-06 G/LSB (used x 100"));
  EXPECT_THAT(out, HasSubstr("mount matrix 1, 0, 0; 0, 1, 0; 0, 0, 1 (" + tree.link(0) + "/in_mount_matrix)"));
  EXPECT_THAT(out, HasSubstr("usable as: MAG\n"));
  EXPECT_THAT(out, HasSubstr("accel x, y, z: scale 0.000598"));
  EXPECT_THAT(out, HasSubstr("mount matrix 0, 1, 0; -1, 0, 0; 0, 0, 1 (" + tree.link(1) + "/in_anglvel_mount_matrix)"));
  EXPECT_THAT(out, HasSubstr("usable as: ACC, GYRO\n"));
  EXPECT_THAT(out, HasSubstr("iio:device2  ads1015  at 0-0048"));
  EXPECT_THAT(out, HasSubstr("usable as: nothing"));
}

TEST(IioCommands, ListWithoutIioSaysSo) {
  TempDir dir;
  std::string out;
  ASSERT_EQ(run_strapdown("iio list --sysfs-root " + dir.file("empty"), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("no IIO devices in " + dir.file("empty") + "/bus/iio/devices"));
}

TEST(IioCommands, RunWithAMissingDeviceExitsTwoListingTheDevicesPresent) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_mpu6050(0);
  std::string out;
  EXPECT_EQ(run_strapdown("run --sensors iio:hmc5883l,mpu6050 --sysfs-root " + tree.root() + " --duration 1 --can-log " +
                              dir.file("can.log"),
                          &out),
            2);
  EXPECT_THAT(out, HasSubstr("strapdown run: MAG: no IIO device 'hmc5883l' (devices present: iio:device0 mpu6050 (0-0068))"));
  EXPECT_EQ(run_strapdown("record --sensors iio:hmc5883l,mpu6050 --sysfs-root " + tree.root() +
                              " --duration 1 --output " + dir.file("s.csv"),
                          &out),
            2);
  EXPECT_THAT(out, HasSubstr("strapdown record: MAG: no IIO device 'hmc5883l'"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("s.csv")));
}

TEST(IioCommands, RunReadsTheDevicesAndSummarisesTheirFaults) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  std::string out;
  EXPECT_EQ(run_strapdown("run --sensors iio:hmc5883l,mpu6050,mpu6050 --sysfs-root " + tree.root() +
                              " --duration 0.5 --can-log " + dir.file("can.log"),
                          &out),
            0)
      << out;
  EXPECT_THAT(out, HasSubstr("MAG iio:device0 (hmc5883l): in_magn_{x,y,z}_raw x scale 9.174e-06 x 100 (driver quirk)"));
  EXPECT_THAT(out, HasSubstr("IIO sensors: read errors 0 (sensor-frames without data), devices lost 0"));
  EXPECT_THAT(out, HasSubstr("reopened 0 (under another iio:deviceN 0)"));
}

TEST(IioCommands, RecordWritesASensorsCsvThatReplayAccepts) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  std::string out;
  ASSERT_EQ(run_strapdown("record --sensors iio:hmc5883l,mpu6050,mpu6050 --sysfs-root " + tree.root() +
                              " --duration 0.5 --output " + dir.file("sensors.csv"),
                          &out),
            0)
      << out;
  const std::string csv = slurp(dir.file("sensors.csv"));
  EXPECT_THAT(csv, HasSubstr("gyro_x_dps,gyro_y_dps,gyro_z_dps"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 51) << "a header and 50 samples at 100 Hz";
  const std::vector<strapdown::testing::Row> rows = strapdown::testing::read_csv(dir.file("sensors.csv"));
  ASSERT_EQ(rows.size(), 50u);
  // The hmc's field in FRD (the x 100 quirk applied), level gravity, time from the first read.
  EXPECT_NEAR(rows[10].at("mag_x_G"), 0.499983, 1e-9);
  EXPECT_NEAR(rows[10].at("mag_z_G"), 0.3999864, 1e-9);
  EXPECT_NEAR(rows[10].at("acc_z_g"), -1.0, 1e-4);
  EXPECT_NEAR(rows[10].at("time_s"), 0.1, 0.05);
  ASSERT_EQ(run_strapdown("replay --input " + dir.file("sensors.csv") + " --output " + dir.file("solution.csv"), &out), 0)
      << out;
  EXPECT_TRUE(std::filesystem::exists(dir.file("solution.csv")));
}

TEST(IioCommands, RecordWithoutAGyroHasNoGyroColumns) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  std::string out;
  ASSERT_EQ(run_strapdown("record --sensors iio:hmc5883l,mpu6050 --sysfs-root " + tree.root() +
                              " --duration 0.1 --output " + dir.file("sensors.csv"),
                          &out),
            0)
      << out;
  EXPECT_THAT(slurp(dir.file("sensors.csv")), Not(HasSubstr("gyro_x_dps")));
}

TEST(IioCommands, SensorsAndSysfsRootComeFromTheConfigToo) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_mpu6050(1);
  std::ofstream(dir.file("c.toml")) << "[sensors]\nsource = \"iio:hmc5883l,mpu6050\"\n[iio]\nsysfs_root = \""
                                    << tree.root() << "\"\n";
  std::string out;
  ASSERT_EQ(run_strapdown("record --config " + dir.file("c.toml") + " --duration 0.1 --output " + dir.file("s.csv"), &out), 0)
      << out;
  EXPECT_THAT(out, HasSubstr("MAG iio:device0 (hmc5883l)"));
  EXPECT_TRUE(std::filesystem::exists(dir.file("s.csv")));
}

TEST(IioCommands, ImplausibleFieldOrBadRotationIsExitTwoBeforeTheNodeStarts) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.set(0, "in_magn_scale", "0.0009174");  // as if the driver were fixed: the node's x 100 makes 50 G
  tree.add_mpu6050(1);
  std::string out;
  EXPECT_EQ(run_strapdown("run --sensors iio:hmc5883l,mpu6050 --sysfs-root " + tree.root() + " --duration 1 --can-log " +
                              dir.file("can.log"),
                          &out),
            2);
  EXPECT_THAT(out, HasSubstr("MAG iio:device0 (hmc5883l) reads |B| = 64"));
  std::ofstream(dir.file("c.toml")) << "[iio]\nmag_rotation = [0, 1, 0, 1, 0, 0, 0, 0, 1]\n";
  EXPECT_EQ(run_strapdown("run --config " + dir.file("c.toml") + " --sensors iio:hmc5883l,mpu6050 --duration 1", &out), 2);
  EXPECT_THAT(out, HasSubstr("key 'iio.mag_rotation' is not a rotation: its determinant is -1"));
}

// ---- The triggered buffer (iio.*_buffer_trigger): /dev/iio:deviceN, a FIFO in the fake tree ----

namespace {

NodeConfig buffered_config(const FakeIioTree& tree, const std::string& mag_trigger, const std::string& acc_trigger = "",
                           const std::string& gyro_trigger = "") {
  NodeConfig config = config_at(tree);
  config.iio.dev_root = tree.dev_root();
  config.iio.mag_buffer_trigger = mag_trigger;
  config.iio.acc_buffer_trigger = acc_trigger;
  config.iio.gyro_buffer_trigger = gyro_trigger;
  return config;
}

void put_be16(std::vector<std::uint8_t>& scan, std::size_t at, int value) {
  scan[at] = static_cast<std::uint8_t>((value >> 8) & 0xff);
  scan[at + 1] = static_cast<std::uint8_t>(value & 0xff);
}
void put_le64(std::vector<std::uint8_t>& scan, std::size_t at, std::int64_t value) {
  for (int i = 0; i < 8; ++i) scan[at + i] = static_cast<std::uint8_t>((static_cast<std::uint64_t>(value) >> (8 * i)) & 0xff);
}

// hmc5883l's scan: X, Z, Y big-endian s16 at 0, 2, 4 (the driver's indices), the timestamp at 8.
std::vector<std::uint8_t> hmc_scan(int x, int y, int z, std::int64_t t_ns) {
  std::vector<std::uint8_t> scan(16, 0);
  put_be16(scan, 0, x);
  put_be16(scan, 2, z);
  put_be16(scan, 4, y);
  put_le64(scan, 8, t_ns);
  return scan;
}

// A fake hmc5883l with its buffer, and the test trigger.
void add_buffered_hmc5883l(FakeIioTree& tree, int n) {
  tree.add_hmc5883l(n);
  tree.add_hmc5883l_buffer(n);
  tree.add_trigger(0, "strapdown-test-trig");
}

}  // namespace

TEST(IioSensorPortBuffer, ScanConvertsExactlyAsTheSysfsPathDoesForTheSameRawValues) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_buffered_hmc5883l(tree, 0);
  tree.add_mpu6050(1);
  tree.set(0, "in_mount_matrix", "0, -1, 0; 1, 0, 0; 0, 0, 1");  // a mount matrix and a rotation too
  tree.set_raw(0, "magn", 123, 545, -436);
  SimClock clock;
  NodeConfig sysfs = config_at(tree);
  sysfs.iio.mag_rotation = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
  SensorSample polled;
  {
    IioSensorPort port(sysfs, clock);
    ASSERT_TRUE(port.open(spec("hmc5883l", "mpu6050"))) << port.error();
    EXPECT_FALSE(port.buffered(IioSensorPort::Role::kMag));
    port.read(polled);
  }
  NodeConfig config = buffered_config(tree, "strapdown-test-trig");
  config.iio.mag_rotation = sysfs.iio.mag_rotation;
  tree.push_scan(0, hmc_scan(123, 545, -436, 1));
  IioSensorPort port(config, clock);
  ASSERT_TRUE(port.open(spec("hmc5883l", "mpu6050"))) << port.error();
  EXPECT_TRUE(port.buffered(IioSensorPort::Role::kMag));
  tree.push_scan(0, hmc_scan(123, 545, -436, 2));
  SensorSample s;
  ASSERT_TRUE(port.read(s));
  // The same arithmetic: equal to the last bit, the quirk, mount matrix and rotation included.
  EXPECT_EQ(s.mag_G, polled.mag_G);
  EXPECT_EQ(s.acc_g, polled.acc_g);
  EXPECT_NEAR(s.mag_G.norm(), std::hypot(123.0, 545.0, 436.0) * 9.174e-4, 1e-12);
}

TEST(IioSensorPortBuffer, FrameWithoutANewScanReusesTheNewestOnlyWhileItIsYoungEnough) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_buffered_hmc5883l(tree, 0);
  tree.add_mpu6050(1);
  SimClock clock;
  NodeConfig config = buffered_config(tree, "strapdown-test-trig");
  config.iio.buffer_max_age_s = 0.05;
  IioSensorPort port(config, clock);
  tree.push_scan(0, hmc_scan(0, 545, -436, 1));
  ASSERT_TRUE(port.open(spec("hmc5883l", "mpu6050"))) << port.error();  // read at 0 ms
  SensorSample s;
  clock.set_ns(50 * kNsPerMs);
  port.read(s);
  EXPECT_TRUE(s.mag_G.allFinite()) << "read 50 ms ago: reused";
  EXPECT_EQ(port.counters().repeated_scans, 1u);
  clock.set_ns(51 * kNsPerMs);
  port.read(s);
  EXPECT_FALSE(s.mag_G.allFinite()) << "51 ms: too old, no data";
  EXPECT_TRUE(s.acc_g.allFinite()) << "the accelerometer is polled through sysfs, as before";
  EXPECT_EQ(port.counters().no_new_scan, 1u);
  EXPECT_EQ(port.counters().read_errors, 0u);
  // Three scans since the last frame: the newest is the sample.
  tree.push_scan(0, hmc_scan(0, 100, 0, 2));
  tree.push_scan(0, hmc_scan(0, 200, 0, 3));
  tree.push_scan(0, hmc_scan(0, 545, -436, 4));
  clock.set_ns(60 * kNsPerMs);
  port.read(s);
  expect_near(s.mag_G, 545 * 9.174e-4, 0.0, 436 * 9.174e-4, 1e-12);
  EXPECT_EQ(port.counters().repeated_scans, 1u);
  EXPECT_TRUE(port.sensor_ok(IioSensorPort::Role::kMag));
  EXPECT_EQ(port.counters().devices_lost, 0u);
}

TEST(IioSensorPortBuffer, BufferSilentForAReopenPeriodIsLostCountedAndSetUpAgain) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_buffered_hmc5883l(tree, 0);
  tree.add_mpu6050(1);
  NodeConfig config = buffered_config(tree, "strapdown-test-trig");
  config.iio.reopen_period_s = 1.0;
  config.iio.buffer_max_age_s = 0.0;  // every frame without a new scan is no data
  SimClock clock;
  IioSensorPort port(config, clock);
  tree.push_scan(0, hmc_scan(0, 545, -436, 1));
  ASSERT_TRUE(port.open(spec("hmc5883l", "mpu6050"))) << port.error();
  SensorSample s;
  std::uint64_t lost_at = 0;
  for (std::uint64_t i = 1; i < 200 && lost_at == 0; ++i) {
    clock.set_ns(static_cast<TimeNs>(i) * 10 * kNsPerMs);
    port.read(s);
    EXPECT_FALSE(s.mag_G.allFinite());
    if (!port.sensor_ok(IioSensorPort::Role::kMag)) lost_at = i;
  }
  EXPECT_EQ(lost_at, 101u) << "lost once silent for more than the reopen period (1 s)";
  EXPECT_EQ(port.counters().devices_lost, 1u);
  EXPECT_EQ(port.counters().last_errno, ETIMEDOUT);
  EXPECT_EQ(tree.get(0, "buffer/enable"), "0") << "the lost buffer is stopped";
  // Scans again (the trigger back): the next attempt sets the buffer up and reads them.
  tree.push_scan(0, hmc_scan(0, 545, -436, 5));
  std::uint64_t back = 0;
  for (std::uint64_t i = 102; i < 400 && back == 0; ++i) {
    clock.set_ns(static_cast<TimeNs>(i) * 10 * kNsPerMs);
    port.read(s);
    if (s.mag_G.allFinite()) back = i;
  }
  EXPECT_EQ(back, 201u) << "at the attempt a reopen period after the loss";
  EXPECT_EQ(port.counters().reopened, 1u);
  EXPECT_EQ(tree.get(0, "buffer/enable"), "1");
}

TEST(IioSensorPortBuffer, SampleTimeIsTheScansTimestampWhenEverySensorIsBuffered) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_buffered_hmc5883l(tree, 0);
  tree.add_mpu6050(1);
  // mpu6050's scan: accel x y z (0-2), temp (3, not ours), anglvel x y z (4-6), timestamp (7).
  tree.add_buffer(1, {{"in_accel_x", 0, "be:s16/16>>0"}, {"in_accel_y", 1, "be:s16/16>>0"},
                      {"in_accel_z", 2, "be:s16/16>>0"}, {"in_temp", 3, "be:s16/16>>0"},
                      {"in_anglvel_x", 4, "be:s16/16>>0"}, {"in_anglvel_y", 5, "be:s16/16>>0"},
                      {"in_anglvel_z", 6, "be:s16/16>>0"}, {"in_timestamp", 7, "le:s64/64>>0"}});
  // Accel and gyro without temp: 12 bytes, the timestamp at 16; 24 bytes.
  auto mpu_scan = [](int az, int gz, std::int64_t t_ns) {
    std::vector<std::uint8_t> scan(24, 0);
    put_be16(scan, 4, az);
    put_be16(scan, 10, gz);
    put_le64(scan, 16, t_ns);
    return scan;
  };
  const NodeConfig config = buffered_config(tree, "strapdown-test-trig", "strapdown-test-trig", "strapdown-test-trig");
  SimClock clock(5 * kNsPerSecond);
  IioSensorPort port(config, clock);
  tree.push_scan(0, hmc_scan(0, 545, -436, 1));
  tree.push_scan(1, mpu_scan(16399, 0, 1));
  ASSERT_TRUE(port.open(spec("hmc5883l", "mpu6050", "mpu6050"))) << port.error();
  EXPECT_EQ(tree.get(1, "scan_elements/in_temp_en"), "0");
  EXPECT_EQ(tree.get(1, "scan_elements/in_anglvel_z_en"), "1") << "ACC and GYRO share the device's one buffer";
  clock.set_ns(6 * kNsPerSecond);
  tree.push_scan(0, hmc_scan(0, 545, -436, 6 * kNsPerSecond - 3 * kNsPerMs));
  tree.push_scan(1, mpu_scan(16399, 751, 6 * kNsPerSecond - 2 * kNsPerMs));
  SensorSample s;
  port.read(s);
  EXPECT_EQ(s.time_ns, 6 * kNsPerSecond - 3 * kNsPerMs) << "the magnetometer's scan time, not the read time";
  expect_near(s.acc_g, 0.0, 0.0, -1.0, 1e-5);
  expect_near(s.gyro_dps, 0.0, 0.0, -751 * 0.000133090 * 180.0 / M_PI, 1e-9);
  // A scan time from before the previous sample (a clock the node does not share) is not let run
  // time backwards.
  clock.set_ns(7 * kNsPerSecond);
  tree.push_scan(0, hmc_scan(0, 545, -436, 1000));
  tree.push_scan(1, mpu_scan(16399, 0, 1000));
  port.read(s);
  EXPECT_EQ(s.time_ns, 6 * kNsPerSecond - 3 * kNsPerMs + 1);
}

TEST(IioSensorPortBuffer, StartUpFailuresAreErrorsNamingTheFileOrTheTrigger) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_buffered_hmc5883l(tree, 0);
  tree.add_mpu6050(1);
  SimClock clock;
  {
    IioSensorPort port(buffered_config(tree, "hmc5883l-dev0"), clock);
    EXPECT_FALSE(port.open(spec("hmc5883l", "mpu6050")));
    EXPECT_THAT(port.error(), HasSubstr("MAG iio:device0 (hmc5883l), triggered buffer: no IIO trigger 'hmc5883l-dev0'"));
    EXPECT_THAT(port.error(), HasSubstr("triggers present: strapdown-test-trig"));
  }
  {
    IioSensorPort port(buffered_config(tree, "", "strapdown-test-trig"), clock);
    EXPECT_FALSE(port.open(spec("hmc5883l", "mpu6050")));
    EXPECT_THAT(port.error(), HasSubstr("ACC iio:device1 (mpu6050), triggered buffer: iio:device1 has no triggered buffer"));
  }
  {
    IioSensorPort port(buffered_config(tree, "strapdown-test-trig"), clock);
    EXPECT_FALSE(port.open(spec("hmc5883l", "mpu6050"))) << "no scan at start-up";
    EXPECT_THAT(port.error(), HasSubstr("no scan from " + tree.dev_root() + "/iio:device0 within 1000 ms"));
    EXPECT_THAT(port.error(), HasSubstr("'strapdown-test-trig' firing?"));
  }
  tree.set(0, "scan_elements/in_magn_z_type", "be:s16/16>>0 ???");
  {
    IioSensorPort port(buffered_config(tree, "strapdown-test-trig"), clock);
    EXPECT_FALSE(port.open(spec("hmc5883l", "mpu6050")));
    EXPECT_THAT(port.error(), HasSubstr("scan_elements/in_magn_z_type is not a scan type the node reads"));
  }
  {
    tree.add_buffer(1, {{"in_accel_x", 0, "be:s16/16>>0"}});
    IioSensorPort port(buffered_config(tree, "", "strapdown-test-trig", ""), clock);
    EXPECT_FALSE(port.open(spec("hmc5883l", "mpu6050", "mpu6050")));
    EXPECT_THAT(port.error(), HasSubstr("'iio.acc_buffer_trigger' and 'iio.gyro_buffer_trigger' must be the same"));
  }
}

TEST(IioCommands, RunReadsTheBufferTheConfigNamesAndStopsItAtExit) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  add_buffered_hmc5883l(tree, 0);
  tree.add_mpu6050(1);
  for (int i = 0; i < 100; ++i) tree.push_scan(0, hmc_scan(i % 2, 545, -436, i + 1));
  std::ofstream(dir.file("c.toml")) << "[iio]\nsysfs_root = \"" << tree.root() << "\"\ndev_root = \"" << tree.dev_root()
                                    << "\"\nmag_buffer_trigger = \"strapdown-test-trig\"\n";
  std::string out;
  EXPECT_EQ(run_strapdown("run --config " + dir.file("c.toml") + " --sensors iio:hmc5883l,mpu6050 --duration 0.3 --can-log " +
                              dir.file("can.log"),
                          &out),
            0)
      << out;
  EXPECT_THAT(out, HasSubstr("triggered buffer: in_magn_x be:s16/16>>0 @0, in_magn_y be:s16/16>>0 @4, "
                             "in_magn_z be:s16/16>>0 @2, in_timestamp le:s64/64>>0 @8; 16 bytes a scan"));
  EXPECT_THAT(out, HasSubstr("IIO read time a frame (mean): MAG"));
  EXPECT_THAT(out, HasSubstr("us (buffer) ACC"));
  EXPECT_THAT(out, HasSubstr("us (sysfs)"));
  EXPECT_EQ(tree.get(0, "buffer/enable"), "0") << "stopped at exit";
  // A scan type the node does not read: exit 2 before the loop, naming the file.
  tree.set(0, "scan_elements/in_magn_x_type", "le:s16/16X3>>0");
  EXPECT_EQ(run_strapdown("run --config " + dir.file("c.toml") + " --sensors iio:hmc5883l,mpu6050 --duration 0.3", &out), 2)
      << out;
  EXPECT_THAT(out, HasSubstr("scan_elements/in_magn_x_type is not a scan type the node reads"));
}
