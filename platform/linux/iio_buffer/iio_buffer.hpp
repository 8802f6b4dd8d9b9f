// One IIO device's triggered buffer (/dev/iio:deviceN): the scan layout the kernel packs, its
// set-up through sysfs (trigger, scan elements, length, enable), and each frame's drain of the
// scans that arrived. IioSensorPort uses it where the config names a trigger for a sensor; the
// numbers it returns are raw values, converted there exactly as the sysfs *_raw values are.
// Design note: README.md here.
//
// open() allocates (names, paths, messages); drain(), value() and reopen() do not: the read goes
// into a member array, the sysfs writes use names kept from open() and a stack buffer.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "interfaces/clock_port.hpp"

namespace strapdown {

// A scan element's `*_type` attribute, "le:s12/16>>4": byte order, sign, the bits that carry the
// value, the bits it occupies in the scan, and how far it sits from bit 0. "X2" after the storage
// bits (repeat) is accepted; a repeated element has repeat x storage bits.
struct IioScanType {
  bool big_endian = false;
  bool is_signed = false;
  unsigned bits = 0;          // 1..64, <= storage_bits
  unsigned storage_bits = 0;  // 8, 16, 32 or 64
  unsigned shift = 0;         // < storage_bits
  unsigned repeat = 1;
  std::size_t storage_bytes() const { return storage_bits / 8 * repeat; }
};
// False for anything else: unknown byte order, a sign letter other than s/u, bits beyond storage,
// a storage size that is not a power-of-two byte count, trailing text.
bool parse_iio_scan_type(const char* text, IioScanType& out);

// One enabled element: its order in the scan (`*_index`), its type and where it starts.
struct IioScanElement {
  std::string name;  // "in_magn_x", "in_timestamp"
  int index = -1;
  IioScanType type;
  std::size_t offset_bytes = 0;  // set by iio_scan_layout
};
// The kernel's packing (industrialio-buffer.c, iio_compute_scan_bytes): elements in index order,
// each at the next multiple of its own size, the whole scan padded to a multiple of its largest
// element (so the timestamp, an s64, sits at a multiple of 8). Sets each offset; returns the scan's
// size in bytes.
std::size_t iio_scan_layout(std::vector<IioScanElement>& elements);
// The element's value in `scan`: its bytes in its byte order, shifted down, masked to its bits,
// sign-extended when signed.
long long iio_scan_value(const std::uint8_t* scan, const IioScanElement& element);

class IioBuffer {
 public:
  static constexpr std::size_t kMaxScanBytes = 256;
  static constexpr std::size_t kReadBytes = 4096;  // one read takes up to this many bytes of scans
  static constexpr unsigned kLengthScans = 64;     // buffer/length: scans the kernel keeps
  enum class Drain { kNewScan, kNoScan, kError };

  IioBuffer() = default;
  ~IioBuffer();
  IioBuffer(const IioBuffer&) = delete;
  IioBuffer& operator=(const IioBuffer&) = delete;

  // Start-up: `device_folder` is SYSFS_ROOT/bus/iio/devices/iio:deviceN, `char_device` its
  // /dev/iio:deviceN, `trigger` the name of an IIO trigger under SYSFS_ROOT/bus/iio/devices,
  // `channels` the elements wanted ("in_magn_x", ...). The timestamp is enabled when the device
  // has one (timestamps then come from the monotonic clock: current_timestamp_clock). Every other
  // element is disabled, so the scan holds exactly these. False with `error` naming the file.
  bool open(const std::string& sysfs_root, const std::string& device_folder, const std::string& device_id,
            const std::string& dev_root, const std::string& trigger, const std::vector<std::string>& channels,
            std::string& error);
  // The same set-up again on the device folder `folder_fd` (the device found again, maybe as
  // another iio:deviceN): the names and the layout from open(). Allocates nothing.
  bool reopen(int folder_fd, const char* device_id);
  // Reads every whole scan there is and keeps the newest. kError: errno in `error_errno` (the
  // device is gone or failing: close() it). Allocates nothing.
  Drain drain(int& error_errno);
  // Buffer disabled and the character device closed (at exit, and when the device is lost).
  void close();
  // Waits up to `timeout_ms` for a scan to be readable (start-up only).
  bool wait_readable(int timeout_ms) const;

  bool is_open() const { return fd_ >= 0; }
  // The raw value of channel `slot` (its place in `channels` of open()) in the newest scan.
  long long value(std::size_t slot) const { return iio_scan_value(newest_.data(), elements_[slot]); }
  bool has_timestamp() const { return timestamp_slot_ >= 0; }
  TimeNs timestamp_ns() const { return static_cast<TimeNs>(value(static_cast<std::size_t>(timestamp_slot_))); }
  std::size_t scan_bytes() const { return scan_bytes_; }
  const char* char_device() const { return char_device_.data(); }
  std::uint32_t partial_reads() const { return partial_reads_; }
  // "in_magn_x le:s16/16>>0 @0, ... , in_timestamp le:s64/64>>0 @8; 16 bytes a scan, trigger NAME".
  std::string describe() const;

 private:
  // Each set-up step, in order, on the device folder: 0 or the errno; `failed` the file.
  int set_up(int folder_fd, const char*& failed);
  bool open_char_device(std::string& error);

  std::vector<IioScanElement> elements_;      // in the caller's order; the timestamp last
  std::vector<std::string> enable_files_;     // scan_elements/NAME_en, same order
  int timestamp_slot_ = -1;
  std::size_t scan_bytes_ = 0;
  std::string trigger_;
  std::string dev_root_;
  std::string trigger_text_;  // trigger_ and a newline, as written
  int folder_fd_ = -1;        // kept: the buffer is disabled there at close()
  int fd_ = -1;
  std::array<char, 256> char_device_{};
  alignas(8) std::array<std::uint8_t, kReadBytes> read_{};
  alignas(8) std::array<std::uint8_t, kMaxScanBytes> newest_{};
  std::uint32_t partial_reads_ = 0;
};

}  // namespace strapdown
