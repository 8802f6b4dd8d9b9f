// Linux IIO sensors (industrial I/O: /sys/bus/iio/devices/iio:deviceN) as a source of physical
// samples. A magnetometer chip behind an IIO driver has done its own offset handling, so its
// samples skip the set/reset stage, like a recorded sensors.csv. Design note: README.md here;
// the user's side (parts, frames, udev): docs/hardware.md.
//
// Everything that allocates (the folder scan, paths, the messages) happens in open(); read()
// does one pread per axis on files kept open, a parse into a stack buffer and a fixed 3x3
// product. A device that fails at run time (EIO, ETIMEDOUT, ENODEV after an unbind, a read that
// returns nothing) gives NaN on its axes in that frame (sensor_acquisition flags *_not_finite, so
// the heading and attitude are invalid), is counted, and is opened again at the same paths once
// per iio.reopen_period_s, without allocating -- looked for by the selector the user gave, so a
// device the kernel numbers anew after an unbind/bind or a module reload is found again.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "interfaces/clock_port.hpp"
#include "interfaces/messages.hpp"
#include "interfaces/physical_sample_port.hpp"
#include "libraries/node_config/node_config.hpp"
#include "platform/linux/iio_buffer/iio_buffer.hpp"

namespace strapdown {

// One IIO device as its folder shows it.
struct IioDeviceInfo {
  std::string id;           // "iio:device0"
  std::string path;         // SYSFS_ROOT/bus/iio/devices/iio:device0
  std::string real_path;    // links followed: where the device sits on its bus
  std::string name;         // the `name` attribute ("hmc5883l")
  std::string bus_address;  // the parent's folder name, "0-001e" (I2C bus 0, address 0x1e); "" if none
};

// The folder devices are listed in: SYSFS_ROOT/bus/iio/devices.
std::string iio_devices_folder(const std::string& sysfs_root);
// Every device there, in iio:deviceN order. An absent folder is no devices (a kernel without
// IIO), not an error; an unreadable one is (error set, empty list).
std::vector<IioDeviceInfo> list_iio_devices(const std::string& sysfs_root, std::string& error);
// "iio:device0 hmc5883l (0-001e), iio:device1 mpu6050 (0-0068)", or "none".
std::string iio_device_summary(const std::vector<IioDeviceInfo>& devices);

// A device picked by one of: NAME (its `name`; must be unique), NAME@BUS-ADDRESS
// ("ads1015@0-0049": several chips share a name), iio:deviceN, or an absolute path to the device
// folder (either /sys/bus/iio/devices/iio:deviceN or its place on the bus, links followed).
// nullopt with `error` naming the selector and listing the devices present.
std::optional<IioDeviceInfo> find_iio_device(const std::vector<IioDeviceInfo>& devices, const std::string& selector,
                                             std::string& error);

// How a lost device is looked for again in the loop: what the user's selector meant, kept from
// open(). A NAME is the one device of that name; NAME@BUS-ADDRESS and a path are that name at that
// place on the bus (the device's parent folder: the I2C client stays while its driver is unbound
// or reloaded); iio:deviceN is that number. Never the number the device had when it was found,
// unless the user asked for it: after an unbind/bind or a module reload the kernel may give the
// same chip another iio:deviceN.
class IioDeviceLocator {
 public:
  enum class By { kNumber, kName, kNameAtPlace };
  static constexpr std::size_t kIdCapacity = 32;  // "iio:device" and a number, NUL-terminated

  // Allocates (start-up): the strings it compares with later.
  void prepare(const std::string& sysfs_root, const std::string& selector, const IioDeviceInfo& found);
  // The folder of the one device that matches, opened O_DIRECTORY (the caller closes it), its id
  // in `id_out`; -1 when none matches or a name matches several. Allocates nothing: getdents64
  // into the member buffer, openat/readlinkat/fstatat, the name read into a stack buffer.
  int open_matching(std::array<char, kIdCapacity>& id_out);
  By by() const { return by_; }

 private:
  bool matches(int folder_fd, const char* id, const struct stat* place) const;

  By by_ = By::kNumber;
  std::string devices_folder_;
  std::string id_;     // kNumber
  std::string name_;   // kName, kNameAtPlace
  std::string place_;  // kNameAtPlace: the parent folder, links followed
  std::array<char, 8192> entries_{};  // getdents64's buffer: sized once, reused each attempt
};

// What one device offers for one quantity: "magn" (gauss), "accel" (m/s^2), "anglvel" (rad/s).
struct IioVectorChannel {
  bool present = false;                   // in_TYPE_x_raw, _y_raw and _z_raw all exist
  std::array<std::string, 3> raw_file;    // full paths
  std::array<std::string, 3> scale_file;  // per axis, or the shared in_TYPE_scale three times
  std::array<std::string, 3> offset_file; // "" when the driver has none (offset 0)
  std::array<double, 3> scale{1, 1, 1};   // as the driver reports it
  std::array<double, 3> offset{0, 0, 0};
  double quirk_factor = 1.0;              // what the node multiplies the scale by (the hmc5843 family: 100)
  std::string quirk;                      // why, in words; "" when none
  Eigen::Matrix3d mount = Eigen::Matrix3d::Identity();  // v_reference = mount * v_chip
  std::string mount_file;                 // the attribute it came from; "" = none (identity)
};
// Reads the attribute files of `type` on `device`. False with `error` when a file exists but
// cannot be read or parsed (permission denied names the file and the fix).
bool describe_iio_channel(const IioDeviceInfo& device, const char* type, IioVectorChannel& out, std::string& error);

// One attribute read into a stack buffer and parsed as a number: 0 or the errno of what failed
// (ENODATA: it read nothing, EINVAL: not a number). Allocates nothing (the loop's reopen path).
int iio_read_number(const char* path, double& out);
// The same for the attribute named by the last part of `path`, in the open device folder
// `folder_fd` (a device found again under another iio:deviceN: the name is kept, the folder is
// new). Allocates nothing.
int iio_read_number_at(int folder_fd, const std::string& path, double& out);
// The last part of `path` (a pointer into it, no copy): the attribute's name.
const char* iio_file_name(const std::string& path);
// A whole decimal integer and trailing white space only (a *_raw value).
bool iio_parse_integer(const char* text, long long& out);
// The start-up message for a failed read of `path` (permission denied names the udev fix).
std::string iio_read_error_text(const std::string& path, int e);

// The drivers whose in_magn_scale is 100x smaller than gauss per LSB (hmc5843 family).
bool iio_magn_scale_is_centigauss_quirk(const std::string& device_name);

// "iio:MAG,ACC[,GYRO]" without the "iio:" prefix, split into selectors.
struct IioSensorsSpec {
  std::string mag;   // "" = no magnetometer (the bridge circuit's tilt sensor alone)
  std::string acc;
  std::string gyro;  // "" = no gyro
};
std::optional<IioSensorsSpec> parse_iio_sensors(const std::string& list, std::string& error);

class IioSensorPort final : public PhysicalSamplePort {
 public:
  enum class Role { kMag, kAcc, kGyro };
  static constexpr double kStandardGravity_m_s2 = 9.80665;
  // Start-up plausibility of the specific force (the node is expected at rest, or near it).
  static constexpr double kMinStartupGravity_g = 0.5;
  // A triggered buffer's first scan must arrive within this at start-up.
  static constexpr int kFirstScanTimeout_ms = 1000;

  struct Counters {
    std::uint32_t read_errors = 0;      // failed reads of one sensor in one frame (its axes NaN)
    std::uint32_t devices_lost = 0;     // a working sensor began to fail
    std::uint32_t reopen_attempts = 0;  // tries to open a lost sensor again
    std::uint32_t reopened = 0;         // ... that worked: the sensor is back
    std::uint32_t renumbered = 0;       // ... of which under another iio:deviceN than before
    int last_errno = 0;                 // of the last failed read (ENODATA: it read nothing)
    std::uint32_t no_new_scan = 0;      // buffered sensor-frames without a scan young enough (axes NaN)
    std::uint32_t repeated_scans = 0;   // buffered sensor-frames that reused the newest scan (iio.buffer_max_age_s)
    // Time spent reading each sensor (MAG, ACC, GYRO; the pread()s or its share of the buffer's
    // drain), on CLOCK_MONOTONIC: the sysfs and buffer paths measured on their own.
    std::array<std::uint64_t, 3> read_ns_total{};
    std::uint64_t frames = 0;
  };

  // config: [iio] (root, rotations, reopen period), [mag]/[acc]/[gyro] limits for the start-up
  // plausibility check. clock: time stamps of the reads and the reopen schedule.
  IioSensorPort(const NodeConfig& config, ClockPort& clock);
  ~IioSensorPort() override;
  IioSensorPort(const IioSensorPort&) = delete;
  IioSensorPort& operator=(const IioSensorPort&) = delete;

  // Finds, opens and checks every device; one sample is read and must be plausible. False with
  // error() (the command line exits 2).
  bool open(const IioSensorsSpec& spec);
  bool read(SensorSample& out) override;

  const std::string& error() const { return error_; }
  const Counters& counters() const { return counters_; }
  bool has_gyro() const { return sensors_[2].configured; }
  bool has_mag() const { return sensors_[0].configured; }
  bool sensor_ok(Role role) const { return sensors_[static_cast<int>(role)].ok; }
  // "iio:device3": where the sensor of `role` was last opened (it may have moved since start-up).
  const char* current_device(Role role) const { return sensors_[static_cast<int>(role)].current_id.data(); }
  // Read from a triggered buffer (iio.*_buffer_trigger), not by sysfs polling.
  bool buffered(Role role) const { return sensors_[static_cast<int>(role)].buffer >= 0; }
  // One line per sensor: role, device, files, scale, matrices (the start-up message).
  std::vector<std::string> describe() const;

 private:
  struct Sensor {
    bool configured = false;
    bool ok = false;
    Role role = Role::kMag;
    std::string device_id;    // as found at start-up (the messages)
    std::string device_name;
    IioDeviceLocator locator;
    std::array<char, IioDeviceLocator::kIdCapacity> current_id{};  // where it is now
    IioVectorChannel channel;
    std::array<int, 3> fd{-1, -1, -1};
    std::array<double, 3> scale_per_lsb{1, 1, 1};  // driver scale x quirk factor
    Eigen::Matrix3d to_body = Eigen::Matrix3d::Identity();  // units x FRD-from-IIO x rotation x mount
    TimeNs next_reopen_ns = 0;
    std::string buffer_trigger;      // "" = sysfs polling
    int buffer = -1;                 // index into buffers_
    std::array<std::size_t, 3> slot{};  // x, y, z: their places in the buffer's channels
  };
  // One device's triggered buffer, shared by the sensors on it (ACC and GYRO of one IMU).
  struct BufferedDevice {
    IioBuffer buffer;
    int owner = -1;            // the sensor whose locator finds the device again
    int sensors = 0;           // the sensors it carries (one chip as ACC and GYRO: 2)
    std::string trigger;
    std::vector<std::string> channels;
    bool ok = false;
    bool fresh = false;        // a new scan this frame
    std::uint64_t drain_ns = 0;  // this frame's drain, shared by the sensors on it
    TimeNs last_scan_ns = 0;   // the node's clock when the last new scan was read
    TimeNs next_reopen_ns = 0;
  };

  bool open_sensor(Sensor& s, const std::vector<IioDeviceInfo>& devices, const std::string& selector,
                   const std::vector<double>& rotation, const char* rotation_key);
  // The raw files and scale/offset, by their names, in the device folder `folder_fd`.
  bool open_files(Sensor& s, int folder_fd, bool report);
  bool reopen(Sensor& s);
  void close_files(Sensor& s);
  bool read_vector(Sensor& s, Eigen::Vector3d& out);
  // (raw + offset) x scale x quirk, then the 3x3 into body FRD: the one conversion of both paths.
  Eigen::Vector3d convert(const Sensor& s, const std::array<long long, 3>& raw) const;
  bool open_buffers();
  void read_buffers(TimeNs now_ns);
  bool reopen_buffer(int index);
  bool check_plausible(const SensorSample& sample);

  // The sections it reads (the device lookup, the plausibility limits at start-up), copied; not
  // the whole NodeConfig with every other section.
  IioConfig iio_;
  MagConfig mag_;
  AccConfig acc_;
  GyroConfig gyro_;
  ClockPort& clock_;
  std::array<Sensor, 3> sensors_;
  std::array<BufferedDevice, 3> buffers_;
  int buffer_count_ = 0;
  TimeNs last_time_ns_ = 0;
  TimeNs reopen_period_ns_;
  TimeNs buffer_max_age_ns_;
  Counters counters_{};
  bool starting_ = false;  // inside open(): failures are put into words
  std::string error_;
};

}  // namespace strapdown
