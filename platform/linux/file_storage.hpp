// The calibration store's slots in one file (config paths.calibration_file): slot A occupies
// bytes [0, 512), slot B bytes [512, 1024). A write replaces one slot's region with pwrite (the
// other region is never touched), sync is fsync of the file -- and, the first time the file is
// created, of its folder, so the file's name is durable too. A file shorter than a slot's region
// reads as a short (truncated) slot; a missing file reads as two missing slots.
#pragma once

#include <string>

#include "interfaces/storage_port.hpp"

namespace strapdown {

class FileStorage final : public StoragePort {
 public:
  static constexpr std::size_t kSlotBytes = 512;

  explicit FileStorage(std::string path) : path_(std::move(path)) {}
  ~FileStorage() override;
  FileStorage(const FileStorage&) = delete;
  FileStorage& operator=(const FileStorage&) = delete;

  std::size_t slot_capacity_bytes() const override { return kSlotBytes; }
  StorageError read_slot(StorageSlot slot, std::span<std::uint8_t> buffer, std::size_t& bytes_read) override;
  StorageError write_slot(StorageSlot slot, std::span<const std::uint8_t> image) override;
  StorageError sync(StorageSlot slot) override;

  const std::string& path() const { return path_; }
  // The system's reason for the last failure (strerror), for messages.
  const std::string& last_error() const { return last_error_; }

 private:
  void discard_if_created();

  std::string path_;
  std::string last_error_;
  int fd_ = -1;           // open for writing between write_slot and sync
  bool created_ = false;  // this object created the file: its folder needs an fsync too
};

}  // namespace strapdown
