#include "platform/linux/iio_sensor_port/iio_sensor_port.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <dirent.h>
#include <fcntl.h>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

#include "interfaces/units.hpp"
#include "platform/linux/monotonic_clock.hpp"

namespace strapdown {
namespace {

constexpr const char* kAxes = "xyz";

bool exists(const std::string& path) {
  struct stat st{};
  return ::stat(path.c_str(), &st) == 0;
}

std::string permission_hint(const std::string& path) {
  return "permission denied reading " + path +
         ": the node's user needs read access to the IIO device's attributes (install the udev rule of "
         "docs/hardware.md, which gives them to group 'iio', and add the user to that group)";
}

// One attribute into a stack buffer: no allocation, so the reopen path in the loop may use it.
// `name` relative to an open device folder (the reopen path), or AT_FDCWD and a path. Returns 0
// or the errno of what failed (ENODATA for an empty read).
int read_small_file_at(int folder_fd, const char* name, char* buffer, std::size_t size) {
  const int fd = ::openat(folder_fd, name, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return errno;
  const ssize_t n = ::pread(fd, buffer, size - 1, 0);
  const int read_errno = errno;
  ::close(fd);
  if (n < 0) return read_errno;
  if (n == 0) return ENODATA;
  buffer[n] = '\0';
  return 0;
}

int read_small_file(const char* path, char* buffer, std::size_t size) {
  return read_small_file_at(AT_FDCWD, path, buffer, size);
}

// A whole decimal number and nothing but trailing white space (sysfs ends lines with '\n').
bool parse_double(const char* text, double& out) {
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(text, &end);
  if (end == text || errno == ERANGE || !std::isfinite(value)) return false;
  while (*end == ' ' || *end == '\n' || *end == '\t') ++end;
  if (*end != '\0') return false;
  out = value;
  return true;
}

bool parse_integer(const char* text, long long& out) {
  char* end = nullptr;
  errno = 0;
  const long long value = std::strtoll(text, &end, 10);
  if (end == text || errno == ERANGE) return false;
  while (*end == ' ' || *end == '\n' || *end == '\t') ++end;
  if (*end != '\0') return false;
  out = value;
  return true;
}


// The attribute's name: the tail of a path built at start-up (no copy).
const char* file_name(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? path.c_str() : path.c_str() + slash + 1;
}

int read_number_at(int folder_fd, const std::string& path, double& out) {
  char buffer[64];
  const int e = read_small_file_at(folder_fd, file_name(path), buffer, sizeof buffer);
  if (e != 0) return e;
  return parse_double(buffer, out) ? 0 : EINVAL;
}

void copy_id(std::array<char, IioDeviceLocator::kIdCapacity>& to, const char* id) {
  std::size_t i = 0;
  for (; id[i] != '\0' && i + 1 < to.size(); ++i) to[i] = id[i];
  to[i] = '\0';
}

int read_number(const std::string& path, double& out) {
  char buffer[64];
  const int e = read_small_file(path.c_str(), buffer, sizeof buffer);
  if (e != 0) return e;
  return parse_double(buffer, out) ? 0 : EINVAL;
}

std::string read_error_text(const std::string& path, int e) {
  if (e == EACCES || e == EPERM) return permission_hint(path);
  if (e == EINVAL) return path + " does not hold a number";
  if (e == ENODATA) return path + " read nothing";
  return "cannot read " + path + ": " + std::strerror(e);
}

// "1, 0, 0; 0, 1, 0; 0, 0, 1": rows, each "a, b, c" (the IIO core's format).
bool parse_mount_matrix(const char* text, Eigen::Matrix3d& out) {
  double v[9] = {};
  const char* p = text;
  for (int i = 0; i < 9; ++i) {
    while (*p == ' ' || *p == ',' || *p == ';' || *p == '\t') ++p;
    char* end = nullptr;
    v[i] = std::strtod(p, &end);
    if (end == p || !std::isfinite(v[i])) return false;
    p = end;
  }
  while (*p == ' ' || *p == '\n') ++p;
  if (*p != '\0') return false;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out(r, c) = v[3 * r + c];
  }
  return true;
}

Eigen::Matrix3d row_major(const std::vector<double>& m) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out(r, c) = m[static_cast<std::size_t>(3 * r + c)];
  }
  return out;
}

std::string matrix_text(const Eigen::Matrix3d& m) {
  std::ostringstream out;
  for (int r = 0; r < 3; ++r) {
    out << (r == 0 ? "" : "; ") << m(r, 0) << ", " << m(r, 1) << ", " << m(r, 2);
  }
  return out.str();
}

const char* role_label(IioSensorPort::Role role) {
  switch (role) {
    case IioSensorPort::Role::kMag: return "MAG";
    case IioSensorPort::Role::kAcc: return "ACC";
    case IioSensorPort::Role::kGyro: return "GYRO";
  }
  return "?";
}

const char* role_type(IioSensorPort::Role role) {
  switch (role) {
    case IioSensorPort::Role::kMag: return "magn";
    case IioSensorPort::Role::kAcc: return "accel";
    case IioSensorPort::Role::kGyro: return "anglvel";
  }
  return "?";
}

// The ABI's reference frame (X right, Y forward, Z up) into body FRD: (Y, X, -Z). A proper
// rotation (det +1), so angular rates map the same way as vectors.
Eigen::Matrix3d frd_from_iio() {
  Eigen::Matrix3d p;
  p << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return p;
}

// The port's own cost, whatever clock the node runs on (a simulated one in tests).
std::uint64_t monotonic_ns() { return static_cast<std::uint64_t>(MonotonicClock{}.now_ns()); }

void store(IioSensorPort::Role role, const Eigen::Vector3d& v, SensorSample& out) {
  switch (role) {
    case IioSensorPort::Role::kMag: out.mag_G = v; break;
    case IioSensorPort::Role::kAcc: out.acc_g = v; break;
    case IioSensorPort::Role::kGyro:
      out.gyro_present = true;
      out.gyro_dps = v;
      break;
  }
}

}  // namespace

int iio_read_number(const char* path, double& out) {
  char buffer[64];
  const int e = read_small_file(path, buffer, sizeof buffer);
  if (e != 0) return e;
  return parse_double(buffer, out) ? 0 : EINVAL;
}
int iio_read_number_at(int folder_fd, const std::string& path, double& out) {
  return read_number_at(folder_fd, path, out);
}
const char* iio_file_name(const std::string& path) { return file_name(path); }
bool iio_parse_integer(const char* text, long long& out) { return parse_integer(text, out); }
std::string iio_read_error_text(const std::string& path, int e) { return read_error_text(path, e); }

std::string iio_devices_folder(const std::string& sysfs_root) { return sysfs_root + "/bus/iio/devices"; }

std::vector<IioDeviceInfo> list_iio_devices(const std::string& sysfs_root, std::string& error) {
  std::vector<IioDeviceInfo> devices;
  const std::string folder = iio_devices_folder(sysfs_root);
  DIR* dir = ::opendir(folder.c_str());
  if (dir == nullptr) {
    if (errno == ENOENT) return devices;
    error = errno == EACCES ? permission_hint(folder) : "cannot list " + folder + ": " + std::strerror(errno);
    return devices;
  }
  while (const dirent* entry = ::readdir(dir)) {
    const std::string id = entry->d_name;
    if (id.rfind("iio:device", 0) != 0) continue;  // triggers live here too
    IioDeviceInfo d;
    d.id = id;
    d.path = folder + "/" + id;
    if (char* real = ::realpath(d.path.c_str(), nullptr)) {
      d.real_path = real;
      std::free(real);
    } else {
      d.real_path = d.path;
    }
    char name[128];
    if (read_small_file((d.path + "/name").c_str(), name, sizeof name) == 0) {
      d.name = name;
      while (!d.name.empty() && (d.name.back() == '\n' || d.name.back() == ' ')) d.name.pop_back();
    }
    // On a real bus the device folder sits in its bus device's folder (…/i2c-0/0-001e/iio:device0).
    const std::size_t slash = d.real_path.rfind('/');
    if (slash != std::string::npos && slash > 0) {
      const std::string parent = d.real_path.substr(0, slash);
      const std::size_t parent_slash = parent.rfind('/');
      const std::string parent_name = parent_slash == std::string::npos ? parent : parent.substr(parent_slash + 1);
      if (parent != folder && parent_name != "devices") d.bus_address = parent_name;
    }
    devices.push_back(std::move(d));
  }
  ::closedir(dir);
  // iio:device2 before iio:device10.
  std::sort(devices.begin(), devices.end(), [](const IioDeviceInfo& a, const IioDeviceInfo& b) {
    return std::atoll(a.id.c_str() + 10) < std::atoll(b.id.c_str() + 10);
  });
  return devices;
}

std::string iio_device_summary(const std::vector<IioDeviceInfo>& devices) {
  if (devices.empty()) return "none";
  std::string out;
  for (const IioDeviceInfo& d : devices) {
    out += (out.empty() ? "" : ", ") + d.id + " " + (d.name.empty() ? "(no name)" : d.name);
    if (!d.bus_address.empty()) out += " (" + d.bus_address + ")";
  }
  return out;
}

std::optional<IioDeviceInfo> find_iio_device(const std::vector<IioDeviceInfo>& devices, const std::string& selector,
                                             std::string& error) {
  std::vector<const IioDeviceInfo*> matches;
  if (!selector.empty() && selector[0] == '/') {
    std::string wanted = selector;
    while (wanted.size() > 1 && wanted.back() == '/') wanted.pop_back();
    if (char* real = ::realpath(wanted.c_str(), nullptr)) {
      wanted = real;
      std::free(real);
    }
    for (const IioDeviceInfo& d : devices) {
      if (d.real_path == wanted || d.path == wanted) matches.push_back(&d);
    }
  } else if (selector.rfind("iio:device", 0) == 0) {
    for (const IioDeviceInfo& d : devices) {
      if (d.id == selector) matches.push_back(&d);
    }
  } else {
    const std::size_t at = selector.find('@');
    const std::string name = selector.substr(0, at);
    const std::string address = at == std::string::npos ? "" : selector.substr(at + 1);
    for (const IioDeviceInfo& d : devices) {
      if (d.name == name && (address.empty() || d.bus_address == address)) matches.push_back(&d);
    }
  }
  if (matches.size() == 1) return *matches[0];
  if (matches.empty()) {
    error = "no IIO device '" + selector + "' (devices present: " + iio_device_summary(devices) + ")";
  } else {
    std::string which;
    for (const IioDeviceInfo* d : matches) {
      which += (which.empty() ? "" : ", ") + d->id + (d->bus_address.empty() ? "" : " at " + d->bus_address);
    }
    error = "IIO device name '" + selector + "' is ambiguous: " + which +
            "; pick one as NAME@BUS-ADDRESS, iio:deviceN or by its path";
  }
  return std::nullopt;
}

void IioDeviceLocator::prepare(const std::string& sysfs_root, const std::string& selector, const IioDeviceInfo& found) {
  devices_folder_ = iio_devices_folder(sysfs_root);
  id_ = found.id;
  name_ = found.name;
  place_.clear();
  const bool by_path = !selector.empty() && selector[0] == '/';
  const bool by_place = selector.find('@') != std::string::npos;
  if (selector.rfind("iio:device", 0) == 0) {
    by_ = By::kNumber;
  } else if (by_path || by_place) {
    const std::size_t slash = found.real_path.rfind('/');
    place_ = slash == std::string::npos ? found.real_path : found.real_path.substr(0, slash);
    by_ = By::kNameAtPlace;
  } else {
    by_ = By::kName;
  }
}

bool IioDeviceLocator::matches(int folder_fd, const char* id, const struct stat* place) const {
  if (by_ == By::kNumber) return std::strcmp(id, id_.c_str()) == 0;
  char name[128];
  if (read_small_file_at(folder_fd, "name", name, sizeof name) != 0) return false;
  std::size_t n = std::strlen(name);
  while (n > 0 && (name[n - 1] == '\n' || name[n - 1] == ' ')) name[--n] = '\0';
  if (std::strcmp(name, name_.c_str()) != 0) return false;
  if (by_ == By::kName) return true;
  // The same place: the device folder's parent is the bus device the user named (compared by
  // inode, so no path is built).
  struct stat parent{};
  return place != nullptr && ::fstatat(folder_fd, "..", &parent, 0) == 0 && parent.st_dev == place->st_dev &&
         parent.st_ino == place->st_ino;
}

int IioDeviceLocator::open_matching(std::array<char, kIdCapacity>& id_out) {
  struct stat place{};
  const bool have_place = by_ == By::kNameAtPlace && ::stat(place_.c_str(), &place) == 0;
  if (by_ == By::kNameAtPlace && !have_place) return -1;  // the bus device itself is gone
  const int list_fd = ::open(devices_folder_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (list_fd < 0) return -1;
  int found_fd = -1;
  int matched = 0;
  for (;;) {
    const ssize_t n = ::getdents64(list_fd, entries_.data(), entries_.size());
    if (n <= 0) break;
    for (ssize_t at = 0; at < n;) {
      const auto* entry = reinterpret_cast<const struct dirent64*>(entries_.data() + at);
      at += entry->d_reclen;
      if (std::strncmp(entry->d_name, "iio:device", 10) != 0) continue;  // triggers live here too
      const int fd = ::openat(list_fd, entry->d_name, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
      if (fd < 0) continue;  // vanished while listed
      if (!matches(fd, entry->d_name, have_place ? &place : nullptr)) {
        ::close(fd);
        continue;
      }
      if (++matched == 1) {
        found_fd = fd;
        copy_id(id_out, entry->d_name);
      } else {
        ::close(fd);  // a name now shared: which one is ours is not known
      }
    }
  }
  ::close(list_fd);
  if (matched != 1) {
    if (found_fd >= 0) ::close(found_fd);
    return -1;
  }
  return found_fd;
}

bool iio_magn_scale_is_centigauss_quirk(const std::string& device_name) {
  // drivers/iio/magnetometer/hmc5843*: its scale tables are the datasheet's gains in gauss/LSB
  // divided by 100 (e.g. 9.174e-6 where the HMC5883L's default gain is 1/1090 = 9.174e-4 G/LSB).
  return device_name == "hmc5843" || device_name == "hmc5883" || device_name == "hmc5883l" ||
         device_name == "hmc5983";
}

bool describe_iio_channel(const IioDeviceInfo& device, const char* type, IioVectorChannel& out, std::string& error) {
  out = IioVectorChannel{};
  const std::string base = device.path + "/in_" + type;
  for (int axis = 0; axis < 3; ++axis) {
    out.raw_file[axis] = base + "_" + kAxes[axis] + "_raw";
    if (!exists(out.raw_file[axis])) return true;  // not offered: present stays false
  }
  out.present = true;
  for (int axis = 0; axis < 3; ++axis) {
    const std::string per_axis = base + "_" + kAxes[axis];
    out.scale_file[axis] = exists(per_axis + "_scale") ? per_axis + "_scale" : base + "_scale";
    if (!exists(out.scale_file[axis])) {
      error = device.id + " (" + device.name + ") has " + out.raw_file[axis] + " but no " + base + "_scale";
      return false;
    }
    if (const int e = read_number(out.scale_file[axis], out.scale[axis]); e != 0) {
      error = read_error_text(out.scale_file[axis], e);
      return false;
    }
    const std::string offset = exists(per_axis + "_offset") ? per_axis + "_offset" : base + "_offset";
    if (exists(offset)) {
      out.offset_file[axis] = offset;
      if (const int e = read_number(offset, out.offset[axis]); e != 0) {
        error = read_error_text(offset, e);
        return false;
      }
    }
  }
  if (std::string(type) == "magn" && iio_magn_scale_is_centigauss_quirk(device.name)) {
    out.quirk_factor = 100.0;
    out.quirk = "the hmc5843-family driver reports in_magn_scale 100x smaller than gauss per LSB: scale x 100";
  }
  // The attribute's name differs by driver: in_mount_matrix (hmc5843), in_accel_mount_matrix and
  // in_anglvel_mount_matrix (inv_mpu6050, whose in_accel_matrix is something else).
  for (const std::string& candidate : {base + "_mount_matrix", device.path + "/in_mount_matrix",
                                      device.path + "/mount_matrix"}) {
    if (!exists(candidate)) continue;
    char text[256];
    if (const int e = read_small_file(candidate.c_str(), text, sizeof text); e != 0) {
      error = read_error_text(candidate, e);
      return false;
    }
    if (!parse_mount_matrix(text, out.mount)) {
      error = candidate + " is not a mount matrix (\"a, b, c; d, e, f; g, h, i\")";
      return false;
    }
    const Eigen::Matrix3d gram = out.mount * out.mount.transpose();
    if ((gram - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3) {
      error = candidate + " = " + matrix_text(out.mount) + " is not orthonormal: the board's firmware is wrong";
      return false;
    }
    out.mount_file = candidate;
    break;
  }
  return true;
}

std::optional<IioSensorsSpec> parse_iio_sensors(const std::string& list, std::string& error) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(list);
  while (std::getline(in, part, ',')) parts.push_back(part);
  if (!list.empty() && list.back() == ',') parts.push_back("");
  if (parts.size() < 2 || parts.size() > 3 ||
      std::any_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty(); })) {
    error = "--sensors iio: takes MAG,ACC or MAG,ACC,GYRO (IIO device names, NAME@BUS-ADDRESS, iio:deviceN or "
            "paths), not 'iio:" + list + "'";
    return std::nullopt;
  }
  IioSensorsSpec spec;
  spec.mag = parts[0];
  spec.acc = parts[1];
  if (parts.size() == 3) spec.gyro = parts[2];
  return spec;
}

IioSensorPort::IioSensorPort(const NodeConfig& config, ClockPort& clock)
    : iio_(config.iio),
      mag_(config.mag),
      acc_(config.acc),
      gyro_(config.gyro),
      clock_(clock),
      reopen_period_ns_(from_seconds(config.iio.reopen_period_s)),
      buffer_max_age_ns_(from_seconds(config.iio.buffer_max_age_s)) {
  sensors_[0].role = Role::kMag;
  sensors_[1].role = Role::kAcc;
  sensors_[2].role = Role::kGyro;
}

IioSensorPort::~IioSensorPort() {
  for (Sensor& s : sensors_) close_files(s);
}

bool IioSensorPort::open(const IioSensorsSpec& spec) {
  std::string list_error;
  const std::vector<IioDeviceInfo> devices = list_iio_devices(iio_.sysfs_root, list_error);
  if (!list_error.empty()) {
    error_ = list_error;
    return false;
  }
  sensors_[0].buffer_trigger = iio_.mag_buffer_trigger;
  sensors_[1].buffer_trigger = iio_.acc_buffer_trigger;
  sensors_[2].buffer_trigger = iio_.gyro_buffer_trigger;
  if ((!spec.mag.empty() && !open_sensor(sensors_[0], devices, spec.mag, iio_.mag_rotation, "iio.mag_rotation")) ||
      !open_sensor(sensors_[1], devices, spec.acc, iio_.acc_rotation, "iio.acc_rotation")) {
    return false;
  }
  if (!spec.gyro.empty()) {
    if (!open_sensor(sensors_[2], devices, spec.gyro, iio_.gyro_rotation, "iio.gyro_rotation")) return false;
    // One chip, one board position: its accelerometer and gyro cannot be rotated differently.
    if (sensors_[2].device_id == sensors_[1].device_id && iio_.gyro_rotation != iio_.acc_rotation) {
      error_ = "ACC and GYRO are one device (" + sensors_[1].device_id + " " + sensors_[1].device_name +
               "): 'iio.acc_rotation' and 'iio.gyro_rotation' must be the same";
      return false;
    }
    // One chip, one buffer: while it runs, the chip's *_raw files refuse reads (EBUSY).
    if (sensors_[2].device_id == sensors_[1].device_id && iio_.gyro_buffer_trigger != iio_.acc_buffer_trigger) {
      error_ = "ACC and GYRO are one device (" + sensors_[1].device_id + " " + sensors_[1].device_name +
               "): 'iio.acc_buffer_trigger' and 'iio.gyro_buffer_trigger' must be the same";
      return false;
    }
  }
  if (!open_buffers()) return false;
  SensorSample first;
  starting_ = true;
  read(first);
  starting_ = false;
  for (const Sensor& s : sensors_) {
    if (s.configured && !s.ok) {
      error_ = std::string(role_label(s.role)) + " " + s.device_id + " (" + s.device_name +
               "): the first read failed: " + error_;
      return false;
    }
  }
  return check_plausible(first);
}

bool IioSensorPort::open_sensor(Sensor& s, const std::vector<IioDeviceInfo>& devices, const std::string& selector,
                                const std::vector<double>& rotation, const char* rotation_key) {
  const char* label = role_label(s.role);
  std::string find_error;
  const std::optional<IioDeviceInfo> device = find_iio_device(devices, selector, find_error);
  if (!device) {
    error_ = std::string(label) + ": " + find_error;
    return false;
  }
  std::string channel_error;
  if (!describe_iio_channel(*device, role_type(s.role), s.channel, channel_error)) {
    error_ = std::string(label) + " " + device->id + " (" + device->name + "): " + channel_error;
    return false;
  }
  if (!s.channel.present) {
    error_ = std::string(label) + ": " + device->id + " (" + device->name + ") has no " + role_type(s.role) +
             " channels (in_" + role_type(s.role) + "_x_raw, _y_raw, _z_raw); `strapdown iio list` shows what it offers";
    return false;
  }
  const std::string problem = rotation_problem(rotation);
  if (!problem.empty()) {
    error_ = std::string("key '") + rotation_key + "' is not a rotation: " + problem;
    return false;
  }
  s.device_id = device->id;
  s.device_name = device->name;
  double unit = 1.0;  // magn: the ABI's unit is already gauss
  if (s.role == Role::kAcc) unit = 1.0 / kStandardGravity_m_s2;  // m/s^2 -> g
  if (s.role == Role::kGyro) unit = 180.0 / M_PI;                // rad/s -> deg/s
  s.to_body = unit * frd_from_iio() * row_major(rotation) * s.channel.mount;
  for (int axis = 0; axis < 3; ++axis) s.scale_per_lsb[axis] = s.channel.scale[axis] * s.channel.quirk_factor;
  s.locator.prepare(iio_.sysfs_root, selector, *device);
  copy_id(s.current_id, device->id.c_str());
  s.configured = true;
  const int folder_fd = ::open(device->path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (folder_fd < 0) {
    error_ = read_error_text(device->path, errno);
    return false;
  }
  const bool opened = open_files(s, folder_fd, true);
  ::close(folder_fd);
  return opened;
}

bool IioSensorPort::reopen(Sensor& s) {
  std::array<char, IioDeviceLocator::kIdCapacity> id{};
  const int folder_fd = s.locator.open_matching(id);
  if (folder_fd < 0) return false;
  const bool opened = open_files(s, folder_fd, false);
  ::close(folder_fd);
  if (!opened) return false;
  if (std::strcmp(id.data(), s.current_id.data()) != 0) ++counters_.renumbered;
  s.current_id = id;
  return true;
}

bool IioSensorPort::open_files(Sensor& s, int folder_fd, bool report) {
  // A buffered sensor reads scans, not *_raw files (which refuse reads while its buffer runs).
  for (int axis = 0; axis < 3 && s.buffer_trigger.empty(); ++axis) {
    s.fd[axis] = ::openat(folder_fd, file_name(s.channel.raw_file[axis]), O_RDONLY | O_CLOEXEC);
    if (s.fd[axis] < 0) {
      if (report) error_ = read_error_text(s.channel.raw_file[axis], errno);
      close_files(s);
      return false;
    }
  }
  // Scale and offset again: a driver that came back may have come back at its default range.
  for (int axis = 0; axis < 3; ++axis) {
    double scale = 0.0;
    if (const int e = read_number_at(folder_fd, s.channel.scale_file[axis], scale); e != 0) {
      if (report) error_ = read_error_text(s.channel.scale_file[axis], e);
      close_files(s);
      return false;
    }
    s.scale_per_lsb[axis] = scale * s.channel.quirk_factor;
    if (!s.channel.offset_file[axis].empty()) {
      double offset = 0.0;
      if (const int e = read_number_at(folder_fd, s.channel.offset_file[axis], offset); e != 0) {
        if (report) error_ = read_error_text(s.channel.offset_file[axis], e);
        close_files(s);
        return false;
      }
      s.channel.offset[axis] = offset;
    }
  }
  s.ok = true;
  return true;
}

void IioSensorPort::close_files(Sensor& s) {
  for (int& fd : s.fd) {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
  s.ok = false;
}

Eigen::Vector3d IioSensorPort::convert(const Sensor& s, const std::array<long long, 3>& raw) const {
  Eigen::Vector3d chip;
  for (int axis = 0; axis < 3; ++axis) {
    chip[axis] = (static_cast<double>(raw[axis]) + s.channel.offset[axis]) * s.scale_per_lsb[axis];
  }
  return s.to_body * chip;
}

bool IioSensorPort::read_vector(Sensor& s, Eigen::Vector3d& out) {
  std::array<long long, 3> raws{};
  for (int axis = 0; axis < 3; ++axis) {
    char buffer[32];
    const ssize_t n = ::pread(s.fd[axis], buffer, sizeof buffer - 1, 0);
    long long raw = 0;
    if (n <= 0) {
      // EIO / ETIMEDOUT from the bus, ENODEV after an unbind; 0 bytes: the file was emptied.
      counters_.last_errno = n < 0 ? errno : ENODATA;
      // Words only at start-up: in the loop a message would allocate.
      if (starting_) error_ = read_error_text(s.channel.raw_file[axis], counters_.last_errno);
      return false;
    }
    buffer[n] = '\0';
    if (!parse_integer(buffer, raw)) {
      counters_.last_errno = EINVAL;
      if (starting_) error_ = s.channel.raw_file[axis] + " does not hold an integer";
      return false;
    }
    raws[axis] = raw;
  }
  out = convert(s, raws);
  return true;
}

bool IioSensorPort::open_buffers() {
  // The channels of each buffered device, the sensors on one device sharing its buffer.
  for (int i = 0; i < 3; ++i) {
    Sensor& s = sensors_[i];
    if (!s.configured || s.buffer_trigger.empty()) continue;
    int b = 0;
    while (b < buffer_count_ && sensors_[buffers_[b].owner].device_id != s.device_id) ++b;
    if (b == buffer_count_) {
      buffers_[b].owner = i;
      buffers_[b].trigger = s.buffer_trigger;
      ++buffer_count_;
    }
    s.buffer = b;
    ++buffers_[b].sensors;
    for (int axis = 0; axis < 3; ++axis) {
      s.slot[axis] = buffers_[b].channels.size();
      buffers_[b].channels.push_back(std::string("in_") + role_type(s.role) + "_" + kAxes[axis]);
    }
  }
  const TimeNs now_ns = clock_.now_ns();
  for (int b = 0; b < buffer_count_; ++b) {
    BufferedDevice& d = buffers_[b];
    const Sensor& owner = sensors_[d.owner];
    const std::string folder = iio_devices_folder(iio_.sysfs_root) + "/" + owner.device_id;
    std::string buffer_error;
    if (!d.buffer.open(iio_.sysfs_root, folder, owner.device_id, iio_.dev_root, d.trigger, d.channels, buffer_error)) {
      error_ = std::string(role_label(owner.role)) + " " + owner.device_id + " (" + owner.device_name +
               "), triggered buffer: " + buffer_error;
      return false;
    }
    // The trigger must be firing before the loop starts: the first frame's sample is checked.
    if (!d.buffer.wait_readable(kFirstScanTimeout_ms)) {
      error_ = std::string(role_label(owner.role)) + " " + owner.device_id + " (" + owner.device_name +
               "): no scan from " + d.buffer.char_device() + " within " + std::to_string(kFirstScanTimeout_ms) +
               " ms: is the trigger '" + d.trigger + "' firing? (a data-ready trigger needs the chip's interrupt line)";
      return false;
    }
    d.ok = true;
    d.last_scan_ns = now_ns;
  }
  return true;
}

bool IioSensorPort::reopen_buffer(int index) {
  BufferedDevice& b = buffers_[index];
  Sensor& owner = sensors_[b.owner];
  std::array<char, IioDeviceLocator::kIdCapacity> id{};
  const int folder_fd = owner.locator.open_matching(id);
  if (folder_fd < 0) return false;
  bool opened = b.buffer.reopen(folder_fd, id.data());
  // Scale and offset again for every sensor on it (a driver back at its default range).
  for (Sensor& s : sensors_) {
    if (opened && s.configured && s.buffer == index) opened = open_files(s, folder_fd, false);
  }
  ::close(folder_fd);
  if (!opened) {
    b.buffer.close();
    return false;
  }
  if (std::strcmp(id.data(), owner.current_id.data()) != 0) ++counters_.renumbered;
  for (Sensor& s : sensors_) {
    if (s.configured && s.buffer == index) s.current_id = id;
  }
  return true;
}

void IioSensorPort::read_buffers(TimeNs now_ns) {
  for (int i = 0; i < buffer_count_; ++i) {
    BufferedDevice& b = buffers_[i];
    b.fresh = false;
    b.drain_ns = 0;
    if (!b.ok && now_ns >= b.next_reopen_ns) {
      ++counters_.reopen_attempts;
      b.next_reopen_ns = now_ns + reopen_period_ns_;
      if (reopen_buffer(i)) {
        ++counters_.reopened;
        b.ok = true;
        b.last_scan_ns = now_ns;
      }
    }
    if (!b.ok) continue;
    int e = 0;
    const std::uint64_t start_ns = monotonic_ns();
    const IioBuffer::Drain got = b.buffer.drain(e);
    b.drain_ns = monotonic_ns() - start_ns;
    if (got == IioBuffer::Drain::kNewScan) {
      b.fresh = true;
      b.last_scan_ns = now_ns;
      continue;
    }
    // A read error (ENODEV after an unbind, EIO), or no scan for a reopen period (the trigger
    // stopped, the driver's handler fails): the device is lost, as a failed sysfs read makes it.
    if (got == IioBuffer::Drain::kError || now_ns - b.last_scan_ns > reopen_period_ns_) {
      counters_.last_errno = got == IioBuffer::Drain::kError ? e : ETIMEDOUT;
      if (starting_) error_ = std::string(b.buffer.char_device()) + ": " + std::strerror(counters_.last_errno);
      ++counters_.devices_lost;
      b.buffer.close();
      b.ok = false;
      b.next_reopen_ns = now_ns + reopen_period_ns_;
    }
  }
}

bool IioSensorPort::read(SensorSample& out) {
  const TimeNs now_ns = clock_.now_ns();
  out = SensorSample{};
  out.time_ns = now_ns;
  const double nan = std::nan("");
  read_buffers(now_ns);
  bool all_stamped = buffer_count_ > 0;
  TimeNs scan_ns = 0;
  for (Sensor& s : sensors_) {
    if (!s.configured) continue;
    Eigen::Vector3d v(nan, nan, nan);
    if (s.buffer >= 0) {
      const BufferedDevice& b = buffers_[s.buffer];
      s.ok = b.ok;
      const bool young = b.ok && !b.fresh && now_ns - b.last_scan_ns <= buffer_max_age_ns_;
      if (b.ok && (b.fresh || young)) {
        std::array<long long, 3> raw{};
        for (int axis = 0; axis < 3; ++axis) raw[axis] = b.buffer.value(s.slot[axis]);
        v = convert(s, raw);
        if (b.buffer.has_timestamp() && scan_ns == 0) scan_ns = b.buffer.timestamp_ns();
        // A reused scan is stamped when it is read again (its own time would not advance).
        all_stamped = all_stamped && b.fresh && b.buffer.has_timestamp();
        if (young) ++counters_.repeated_scans;
      } else {
        // Never an old scan as new: too old is no data (sensor_acquisition flags NaN).
        all_stamped = false;
        if (b.ok) {
          ++counters_.no_new_scan;
          if (starting_) error_ = std::string("no scan in ") + b.buffer.char_device();
        } else {
          ++counters_.read_errors;
        }
      }
      // Its share of the drain: one device's scan carries every sensor on it.
      counters_.read_ns_total[static_cast<int>(s.role)] += b.drain_ns / static_cast<std::uint64_t>(b.sensors);
      store(s.role, v, out);
      continue;
    }
    all_stamped = false;
    if (!s.ok && now_ns >= s.next_reopen_ns) {
      // Looked for again by the user's selector (it may be back under another number); the
      // listing, open() and pread() allocate nothing.
      ++counters_.reopen_attempts;
      s.next_reopen_ns = now_ns + reopen_period_ns_;
      if (reopen(s)) ++counters_.reopened;
    }
    const std::uint64_t start_ns = monotonic_ns();
    const bool read_failed = s.ok && !read_vector(s, v);
    counters_.read_ns_total[static_cast<int>(s.role)] += monotonic_ns() - start_ns;
    if (read_failed) {
      ++counters_.read_errors;
      ++counters_.devices_lost;
      close_files(s);
      s.next_reopen_ns = now_ns + reopen_period_ns_;
      v = Eigen::Vector3d(nan, nan, nan);
    } else if (!s.ok) {
      ++counters_.read_errors;
    }
    // A sensor that failed gives NaN: sensor_acquisition flags it not finite, never stale.
    store(s.role, v, out);
  }
  // Every sensor from a time-stamped scan: the sample is when the chip was read, on the node's
  // clock (the buffers' current_timestamp_clock is monotonic), kept after the previous sample and
  // not after now, so the filters never see time run backwards.
  ++counters_.frames;
  if (all_stamped && scan_ns > 0) out.time_ns = std::min(now_ns, std::max(scan_ns, last_time_ns_ + 1));
  last_time_ns_ = out.time_ns;
  return true;
}

bool IioSensorPort::check_plausible(const SensorSample& sample) {
  std::ostringstream out;
  const Sensor& mag = sensors_[0];
  const double field_G = sample.mag_G.norm();
  if (mag.configured && !(field_G >= mag_.min_field_G && field_G <= mag_.max_field_G)) {
    out << "MAG " << mag.device_id << " (" << mag.device_name << ") reads |B| = " << field_G
        << " G after scaling, outside [" << mag_.min_field_G << ", " << mag_.max_field_G
        << "] G (mag.min_field_G, mag.max_field_G): not the Earth's field. A wrong in_magn_scale (a driver "
           "whose unit is not gauss: the node knows only the hmc5843 family's 100x quirk), a magnet nearby, or "
           "a dead chip; `strapdown iio list` shows the scale";
    error_ = out.str();
    return false;
  }
  const Sensor& acc = sensors_[1];
  const double force_g = sample.acc_g.norm();
  if (!(force_g >= kMinStartupGravity_g && force_g <= acc_.max_g)) {
    out << "ACC " << acc.device_id << " (" << acc.device_name << ") reads |f| = " << force_g
        << " g after scaling, outside [" << kMinStartupGravity_g << ", " << acc_.max_g
        << "] g (at rest it is 1 g): a wrong in_accel_scale (the ABI's unit is m/s^2) or a dead chip";
    error_ = out.str();
    return false;
  }
  if (has_gyro()) {
    const Sensor& gyro = sensors_[2];
    const double rate_dps = sample.gyro_dps.cwiseAbs().maxCoeff();
    if (!(rate_dps <= gyro_.max_dps)) {
      out << "GYRO " << gyro.device_id << " (" << gyro.device_name << ") reads " << rate_dps
          << " deg/s on an axis after scaling, beyond gyro.max_dps = " << gyro_.max_dps
          << ": a wrong in_anglvel_scale (the ABI's unit is rad/s) or a dead chip";
      error_ = out.str();
      return false;
    }
  }
  error_.clear();
  return true;
}

std::vector<std::string> IioSensorPort::describe() const {
  std::vector<std::string> lines;
  for (const Sensor& s : sensors_) {
    if (!s.configured) continue;
    std::ostringstream line;
    line << role_label(s.role) << " " << s.device_id << " (" << s.device_name << "): in_" << role_type(s.role)
         << "_{x,y,z}_raw x scale " << s.channel.scale[0];
    if (s.channel.quirk_factor != 1.0) line << " x " << s.channel.quirk_factor << " (driver quirk)";
    line << ", mount matrix " << (s.channel.mount_file.empty() ? "identity (none given)" : matrix_text(s.channel.mount))
         << ", to body FRD " << matrix_text(s.to_body);
    if (s.buffer >= 0) line << "; triggered buffer: " << buffers_[s.buffer].buffer.describe();
    lines.push_back(line.str());
  }
  return lines;
}

}  // namespace strapdown
