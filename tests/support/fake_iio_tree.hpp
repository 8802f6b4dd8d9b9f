// Test support: a fake sysfs tree in a temporary folder, laid out as the kernel lays out IIO:
//   ROOT/devices/platform/i2c-0/0-001e/iio:device0/{name, in_magn_x_raw, in_magn_scale, ...}
//   ROOT/bus/iio/devices/iio:device0 -> ../../../devices/platform/i2c-0/0-001e/iio:device0
// so the node's lookup by name, by bus address and by path runs as it does on /sys.
#pragma once

#include <cstdint>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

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
      if (entry.is_regular_file()) std::filesystem::resize_file(entry.path(), 0);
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
  // A triggered buffer on device N, as the IIO core lays it out: buffer/{enable,length},
  // trigger/current_trigger, current_timestamp_clock, and per element scan_elements/NAME_{en,index,type}
  // (every element disabled). Its character device is a FIFO at DEV_ROOT/iio:deviceN (ROOT/dev),
  // held open here for writing, so the scans a test writes wait for the node's read as the
  // kernel's buffer would, and a read finds nothing (EAGAIN) when there is none.
  struct ScanElement {
    std::string name;  // "in_magn_x"
    int index;
    std::string type;  // "le:s16/16>>0"
  };
  void add_buffer(int n, const std::vector<ScanElement>& elements) {
    std::filesystem::create_directories(folders_.at(n) + "/buffer");
    std::filesystem::create_directories(folders_.at(n) + "/trigger");
    std::filesystem::create_directories(folders_.at(n) + "/scan_elements");
    set(n, "buffer/enable", "0");
    set(n, "buffer/length", "2");
    set(n, "trigger/current_trigger", "");
    set(n, "current_timestamp_clock", "realtime");
    for (const ScanElement& e : elements) {
      set(n, "scan_elements/" + e.name + "_en", "0");
      set(n, "scan_elements/" + e.name + "_index", std::to_string(e.index));
      set(n, "scan_elements/" + e.name + "_type", e.type);
    }
    std::filesystem::create_directories(dev_root());
    const std::string fifo = dev_root() + "/iio:device" + std::to_string(n);
    ::mkfifo(fifo.c_str(), 0600);
    if (fifo_fd_.count(n) == 0) fifo_fd_[n] = ::open(fifo.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  }
  // hmc5883l's buffer as the real driver lays it out (seen in the guest, tests/iio_vm/): its
  // registers' order X, Z, Y (indices 0, 1, 2), big-endian s16, then the timestamp at 8.
  void add_hmc5883l_buffer(int n) {
    add_buffer(n, {{"in_magn_x", 0, "be:s16/16>>0"}, {"in_magn_z", 1, "be:s16/16>>0"},
                   {"in_magn_y", 2, "be:s16/16>>0"}, {"in_timestamp", 3, "le:s64/64>>0"}});
  }
  // An IIO trigger `triggerK` named `name` under bus/iio/devices.
  void add_trigger(int k, const std::string& name) const {
    const std::string dir = root_ + "/bus/iio/devices/trigger" + std::to_string(k);
    std::filesystem::create_directories(dir);
    std::ofstream(dir + "/name") << name << "\n";
  }
  std::string dev_root() const { return root_ + "/dev"; }
  std::string get(int n, const std::string& attribute) const {
    std::ifstream in(folders_.at(n) + "/" + attribute);
    std::string value;
    std::getline(in, value);
    return value;
  }
  // Scans into device N's buffer, as the kernel packs them (the test builds the bytes).
  void push_scan(int n, const std::vector<std::uint8_t>& bytes) const {
    (void)!::write(fifo_fd_.at(n), bytes.data(), bytes.size());
  }
  ~FakeIioTree() {
    for (const auto& [n, fd] : fifo_fd_) ::close(fd);
  }
  FakeIioTree(const FakeIioTree&) = delete;
  FakeIioTree& operator=(const FakeIioTree&) = delete;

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
  std::map<int, int> fifo_fd_;
};

}  // namespace strapdown::testing
