// Test support: a fake sysfs tree in a temporary folder, laid out as the kernel lays out IIO:
//   ROOT/devices/platform/i2c-0/0-001e/iio:device0/{name, in_magn_x_raw, in_magn_scale, ...}
//   ROOT/bus/iio/devices/iio:device0 -> ../../../devices/platform/i2c-0/0-001e/iio:device0
// so the node's lookup by name, by bus address and by path runs as it does on /sys.
#pragma once

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

namespace strapdown::testing {

class FakeIioTree {
 public:
  explicit FakeIioTree(std::string root) : root_(std::move(root)) {
    std::filesystem::create_directories(root_ + "/bus/iio/devices");
    std::filesystem::create_directories(root_ + "/devices/platform/i2c-0");
  }
  const std::string& root() const { return root_; }
  std::string link(int n) const { return root_ + "/bus/iio/devices/iio:device" + std::to_string(n); }
  std::string folder(int n) const { return folders_.at(n); }

  // A device `iio:deviceN` named `name` at bus address `address` ("0-001e").
  void add_device(int n, const std::string& name, const std::string& address) {
    const std::string dir = root_ + "/devices/platform/i2c-0/" + address + "/iio:device" + std::to_string(n);
    std::filesystem::create_directories(dir);
    folders_[n] = dir;
    std::filesystem::create_directory_symlink("../../../devices/platform/i2c-0/" + address + "/iio:device" +
                                                  std::to_string(n),
                                              link(n));
    set(n, "name", name);
  }
  // An attribute file of device N, written whole (as sysfs shows it: the value and a newline).
  void set(int n, const std::string& attribute, const std::string& value) const {
    // Rewritten in place (truncated, not replaced): a kept-open file then reads the new value,
    // as it does on sysfs.
    std::ofstream(folders_.at(n) + "/" + attribute, std::ios::out | std::ios::trunc) << value << "\n";
  }
  // in_TYPE_{x,y,z}_raw.
  void set_raw(int n, const std::string& type, long long x, long long y, long long z) const {
    set(n, "in_" + type + "_x_raw", std::to_string(x));
    set(n, "in_" + type + "_y_raw", std::to_string(y));
    set(n, "in_" + type + "_z_raw", std::to_string(z));
  }
  // A device unbound: its files empty (a file kept open then reads nothing, where sysfs would
  // return ENODEV; the node treats both as a failed read) and its folders gone.
  void remove_device(int n) {
    for (const auto& entry : std::filesystem::directory_iterator(folders_.at(n))) {
      std::filesystem::resize_file(entry.path(), 0);
    }
    std::filesystem::remove(link(n));
    std::filesystem::remove_all(folders_.at(n));
  }

  // The standard parts, identity mount matrices unless one is given.
  void add_hmc5883l(int n, const std::string& address = "0-001e") {
    add_device(n, "hmc5883l", address);
    set(n, "in_magn_scale", "0.000009174");  // the driver's value for 1/1090 G per LSB (100x quirk)
    set(n, "in_mount_matrix", "1, 0, 0; 0, 1, 0; 0, 0, 1");
    set_raw(n, "magn", 0, 545, -436);  // 0.5 G forward, 0.4 G down (Y forward, Z up)
  }
  void add_mpu6050(int n, const std::string& address = "0-0068") {
    add_device(n, "mpu6050", address);
    set(n, "in_accel_scale", "0.000598");     // m/s^2 per LSB at +/-2 g
    set(n, "in_anglvel_scale", "0.000133090");  // rad/s per LSB at +/-250 deg/s
    set(n, "in_accel_mount_matrix", "1, 0, 0; 0, 1, 0; 0, 0, 1");
    set(n, "in_anglvel_mount_matrix", "1, 0, 0; 0, 1, 0; 0, 0, 1");
    set(n, "in_accel_matrix", "not a mount matrix");  // the driver has this too; it is something else
    set_raw(n, "accel", 0, 0, 16399);  // 9.8066 m/s^2 up: level at rest
    set_raw(n, "anglvel", 0, 0, 0);
  }
  // World-readable folders (mkdtemp makes 0700), for a test that drops to another user.
  void open_to_everyone() const {
    // Up to, not including, the temporary folder itself (/tmp keeps its own mode).
    const std::string temporary = std::filesystem::temp_directory_path().string();
    for (std::string p = root_; p.size() > temporary.size() && p.rfind(temporary, 0) == 0;
         p = std::filesystem::path(p).parent_path().string()) {
      ::chmod(p.c_str(), 0755);
    }
    for (const auto& entry : std::filesystem::recursive_directory_iterator(root_)) {
      if (entry.is_directory() && !entry.is_symlink()) ::chmod(entry.path().c_str(), 0755);
    }
  }

 private:
  std::string root_;
  std::map<int, std::string> folders_;
};

}  // namespace strapdown::testing
