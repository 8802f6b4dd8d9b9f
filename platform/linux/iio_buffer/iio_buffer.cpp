#include "platform/linux/iio_buffer/iio_buffer.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

namespace strapdown {
namespace {

bool read_unsigned(const char*& p, unsigned& out) {
  if (*p < '0' || *p > '9') return false;
  unsigned long value = 0;
  while (*p >= '0' && *p <= '9') {
    value = value * 10 + static_cast<unsigned long>(*p - '0');
    if (value > 4096) return false;
    ++p;
  }
  out = static_cast<unsigned>(value);
  return true;
}

// One attribute written whole (O_TRUNC: a regular file in the fake tree is then overwritten; sysfs
// ignores it). 0 or the errno. Allocates nothing.
int write_attribute(int folder_fd, const char* name, const char* text) {
  const int fd = ::openat(folder_fd, name, O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) return errno;
  const std::size_t size = std::strlen(text);
  const ssize_t n = ::write(fd, text, size);
  const int write_errno = errno;
  ::close(fd);
  if (n < 0) return write_errno;
  return static_cast<std::size_t>(n) == size ? 0 : EIO;
}

bool read_attribute(const std::string& path, char* buffer, std::size_t size) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const ssize_t n = ::read(fd, buffer, size - 1);
  ::close(fd);
  if (n <= 0) return false;
  buffer[n] = '\0';
  std::size_t length = static_cast<std::size_t>(n);
  while (length > 0 && (buffer[length - 1] == '\n' || buffer[length - 1] == ' ')) buffer[--length] = '\0';
  return true;
}

bool is_folder(const std::string& path) {
  struct stat st{};
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool exists(const std::string& path) {
  struct stat st{};
  return ::stat(path.c_str(), &st) == 0;
}

std::string write_error_text(const std::string& path, int e) {
  if (e == EACCES || e == EPERM) {
    return "permission denied writing " + path +
           ": the triggered buffer needs write access to the device's buffer, trigger and scan_elements "
           "attributes (the udev rule of docs/hardware.md gives them to group 'iio'; add the node's user to it)";
  }
  if (e == ENOENT) return path + " does not exist";
  return "cannot write " + path + ": " + std::strerror(e);
}

}  // namespace

bool parse_iio_scan_type(const char* text, IioScanType& out) {
  IioScanType t;
  const char* p = text;
  if (std::strncmp(p, "le:", 3) == 0) {
    t.big_endian = false;
  } else if (std::strncmp(p, "be:", 3) == 0) {
    t.big_endian = true;
  } else {
    return false;
  }
  p += 3;
  if (*p == 's') {
    t.is_signed = true;
  } else if (*p == 'u') {
    t.is_signed = false;
  } else {
    return false;
  }
  ++p;
  if (!read_unsigned(p, t.bits) || *p++ != '/' || !read_unsigned(p, t.storage_bits)) return false;
  if (*p == 'X') {
    ++p;
    if (!read_unsigned(p, t.repeat) || t.repeat < 1) return false;
  }
  if (p[0] != '>' || p[1] != '>') return false;
  p += 2;
  if (!read_unsigned(p, t.shift)) return false;
  while (*p == '\n' || *p == ' ') ++p;
  if (*p != '\0') return false;
  const bool storage_ok = t.storage_bits == 8 || t.storage_bits == 16 || t.storage_bits == 32 || t.storage_bits == 64;
  if (!storage_ok || t.bits < 1 || t.bits > t.storage_bits || t.shift >= t.storage_bits ||
      t.bits + t.shift > t.storage_bits) {
    return false;
  }
  // A repeated element is an array; this node reads scalars only.
  if (t.repeat != 1) return false;
  out = t;
  return true;
}

std::size_t iio_scan_layout(std::vector<IioScanElement>& elements) {
  std::vector<IioScanElement*> order;
  for (IioScanElement& e : elements) order.push_back(&e);
  std::sort(order.begin(), order.end(), [](const IioScanElement* a, const IioScanElement* b) { return a->index < b->index; });
  std::size_t bytes = 0;
  std::size_t largest = 1;
  for (IioScanElement* e : order) {
    const std::size_t size = e->type.storage_bytes();
    bytes = (bytes + size - 1) / size * size;
    e->offset_bytes = bytes;
    bytes += size;
    largest = std::max(largest, size);
  }
  return (bytes + largest - 1) / largest * largest;
}

long long iio_scan_value(const std::uint8_t* scan, const IioScanElement& element) {
  const IioScanType& t = element.type;
  const std::size_t n = t.storage_bits / 8;
  const std::uint8_t* at = scan + element.offset_bytes;
  std::uint64_t word = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t byte = at[t.big_endian ? i : n - 1 - i];
    word = (word << 8) | byte;
  }
  word >>= t.shift;
  if (t.bits < 64) {
    word &= (std::uint64_t{1} << t.bits) - 1;
    if (t.is_signed && (word >> (t.bits - 1)) != 0) word |= ~((std::uint64_t{1} << t.bits) - 1);
  }
  return static_cast<long long>(word);
}

IioBuffer::~IioBuffer() { close(); }

bool IioBuffer::open(const std::string& sysfs_root, const std::string& device_folder, const std::string& device_id,
                     const std::string& dev_root, const std::string& trigger, const std::vector<std::string>& channels,
                     std::string& error) {
  const std::string scan_folder = device_folder + "/scan_elements";
  if (!is_folder(device_folder + "/buffer") || !is_folder(scan_folder) || !exists(device_folder + "/trigger/current_trigger")) {
    error = device_id + " has no triggered buffer (no " + device_folder + "/buffer, scan_elements or " +
            "trigger/current_trigger): leave its iio.*_buffer_trigger empty (sysfs polling)";
    return false;
  }
  // The trigger must exist: a name the kernel does not know is refused only at the write, with a
  // bare EINVAL.
  std::vector<std::string> triggers;
  const std::string devices = sysfs_root + "/bus/iio/devices";
  if (DIR* dir = ::opendir(devices.c_str())) {
    while (const dirent* entry = ::readdir(dir)) {
      if (std::strncmp(entry->d_name, "trigger", 7) != 0) continue;
      char name[128];
      if (read_attribute(devices + "/" + entry->d_name + "/name", name, sizeof name)) triggers.emplace_back(name);
    }
    ::closedir(dir);
  }
  if (std::find(triggers.begin(), triggers.end(), trigger) == triggers.end()) {
    std::string present;
    for (const std::string& t : triggers) present += (present.empty() ? "" : ", ") + t;
    error = "no IIO trigger '" + trigger + "' under " + devices + " (triggers present: " +
            (present.empty() ? "none" : present) + ")";
    return false;
  }
  elements_.clear();
  enable_files_.clear();
  timestamp_slot_ = -1;
  std::vector<std::string> wanted = channels;
  if (exists(scan_folder + "/in_timestamp_en")) wanted.emplace_back("in_timestamp");
  for (const std::string& name : wanted) {
    IioScanElement e;
    e.name = name;
    const std::string base = scan_folder + "/" + name;
    char text[64] = "";
    if (!exists(base + "_en")) {
      error = device_id + " has no scan element " + base + "_en";
      return false;
    }
    if (!read_attribute(base + "_index", text, sizeof text) || std::sscanf(text, "%d", &e.index) != 1 || e.index < 0) {
      error = "cannot read a scan index from " + base + "_index";
      return false;
    }
    if (!read_attribute(base + "_type", text, sizeof text) || !parse_iio_scan_type(text, e.type)) {
      error = base + "_type is not a scan type the node reads (\"le:s12/16>>4\": le or be, s or u, bits/storage "
              "bits of 8, 16, 32 or 64, shift), it reads '" + std::string(text) + "'";
      return false;
    }
    if (name == "in_timestamp") timestamp_slot_ = static_cast<int>(elements_.size());
    elements_.push_back(e);
    enable_files_.push_back("scan_elements/" + name + "_en");
  }
  scan_bytes_ = iio_scan_layout(elements_);
  if (scan_bytes_ > kMaxScanBytes) {
    error = device_id + ": a scan of " + std::to_string(scan_bytes_) + " bytes is more than the node reads";
    return false;
  }
  trigger_ = trigger;
  trigger_text_ = trigger + "\n";
  dev_root_ = dev_root;
  folder_fd_ = ::open(device_folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (folder_fd_ < 0) {
    error = "cannot open " + device_folder + ": " + std::strerror(errno);
    return false;
  }
  // Stop a buffer a previous process left running (the scan elements cannot change while it runs)
  // and disable every element not ours: the scan must hold exactly the layout computed here.
  if (const int e = write_attribute(folder_fd_, "buffer/enable", "0\n"); e != 0) {
    error = write_error_text(device_folder + "/buffer/enable", e);
    return false;
  }
  if (DIR* dir = ::opendir(scan_folder.c_str())) {
    while (const dirent* entry = ::readdir(dir)) {
      const std::string file = entry->d_name;
      if (file.size() < 4 || file.compare(file.size() - 3, 3, "_en") != 0) continue;
      const std::string relative = "scan_elements/" + file;
      if (std::find(enable_files_.begin(), enable_files_.end(), relative) != enable_files_.end()) continue;
      if (const int e = write_attribute(folder_fd_, relative.c_str(), "0\n"); e != 0) {
        ::closedir(dir);
        error = write_error_text(scan_folder + "/" + file, e);
        return false;
      }
    }
    ::closedir(dir);
  }
  const char* failed = "";
  if (const int e = set_up(folder_fd_, failed); e != 0) {
    error = write_error_text(device_folder + "/" + failed, e);
    close();
    return false;
  }
  std::snprintf(char_device_.data(), char_device_.size(), "%s/%s", dev_root_.c_str(), device_id.c_str());
  return open_char_device(error);
}

int IioBuffer::set_up(int folder_fd, const char*& failed) {
  // Disabled first: trigger and scan elements cannot change while a buffer runs.
  failed = "buffer/enable";
  if (const int e = write_attribute(folder_fd, failed, "0\n"); e != 0) return e;
  failed = "trigger/current_trigger";
  if (const int e = write_attribute(folder_fd, failed, trigger_text_.c_str()); e != 0) return e;
  for (const std::string& file : enable_files_) {
    failed = file.c_str();
    if (const int e = write_attribute(folder_fd, failed, "1\n"); e != 0) return e;
  }
  if (timestamp_slot_ >= 0) {
    // The scan's time on the node's clock (CLOCK_MONOTONIC), not the default wall clock.
    failed = "current_timestamp_clock";
    struct stat st{};
    if (::fstatat(folder_fd, failed, &st, 0) == 0) {
      if (const int e = write_attribute(folder_fd, failed, "monotonic\n"); e != 0) return e;
    }
  }
  char length[16];
  std::snprintf(length, sizeof length, "%u\n", kLengthScans);
  failed = "buffer/length";
  if (const int e = write_attribute(folder_fd, failed, length); e != 0) return e;
  failed = "buffer/enable";
  if (const int e = write_attribute(folder_fd, failed, "1\n"); e != 0) return e;
  return 0;
}

bool IioBuffer::open_char_device(std::string& error) {
  fd_ = ::open(char_device_.data(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    const int e = errno;
    error = "cannot open " + std::string(char_device_.data()) + ": " + std::strerror(e) +
            (e == EACCES ? " (the udev rule of docs/hardware.md gives /dev/iio:* to group 'iio')" : "");
    close();
    return false;
  }
  return true;
}

bool IioBuffer::reopen(int folder_fd, const char* device_id) {
  close();
  folder_fd_ = ::fcntl(folder_fd, F_DUPFD_CLOEXEC, 0);
  if (folder_fd_ < 0) return false;
  const char* failed = "";
  if (set_up(folder_fd_, failed) != 0) {
    close();
    return false;
  }
  std::snprintf(char_device_.data(), char_device_.size(), "%s/%s", dev_root_.c_str(), device_id);
  fd_ = ::open(char_device_.data(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    close();
    return false;
  }
  return true;
}

IioBuffer::Drain IioBuffer::drain(int& error_errno) {
  if (fd_ < 0) {
    error_errno = EBADF;
    return Drain::kError;
  }
  // Whole scans only: the kernel hands out whole scans, and a request that is a multiple of the
  // scan size is never cut.
  const std::size_t request = read_.size() / scan_bytes_ * scan_bytes_;
  bool got = false;
  for (;;) {
    const ssize_t n = ::read(fd_, read_.data(), request);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;  // drained
      error_errno = errno;  // ENODEV after an unbind, EIO, ...
      return Drain::kError;
    }
    if (n == 0) break;  // nothing more (a FIFO or a file standing in for the device)
    const std::size_t whole = static_cast<std::size_t>(n) / scan_bytes_;
    if (static_cast<std::size_t>(n) % scan_bytes_ != 0) ++partial_reads_;
    if (whole > 0) {
      std::memcpy(newest_.data(), read_.data() + (whole - 1) * scan_bytes_, scan_bytes_);
      got = true;
    }
    if (static_cast<std::size_t>(n) < request) break;
  }
  return got ? Drain::kNewScan : Drain::kNoScan;
}

void IioBuffer::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (folder_fd_ >= 0) {
    // Best effort: after an unbind the folder is gone and there is nothing left to stop.
    (void)write_attribute(folder_fd_, "buffer/enable", "0\n");
    ::close(folder_fd_);
  }
  folder_fd_ = -1;
}

bool IioBuffer::wait_readable(int timeout_ms) const {
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & POLLIN) != 0;
}

std::string IioBuffer::describe() const {
  std::ostringstream out;
  for (std::size_t i = 0; i < elements_.size(); ++i) {
    const IioScanElement& e = elements_[i];
    out << (i == 0 ? "" : ", ") << e.name << " " << (e.type.big_endian ? "be:" : "le:") << (e.type.is_signed ? 's' : 'u')
        << e.type.bits << "/" << e.type.storage_bits << ">>" << e.type.shift << " @" << e.offset_bytes;
  }
  out << "; " << scan_bytes_ << " bytes a scan from " << char_device_.data() << ", trigger " << trigger_;
  return out.str();
}

}  // namespace strapdown
