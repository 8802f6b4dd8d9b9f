#include "platform/linux/file_storage.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <sys/stat.h>
#include <unistd.h>

namespace strapdown {
namespace {
off_t offset_of(StorageSlot slot) { return static_cast<off_t>(static_cast<std::size_t>(slot) * FileStorage::kSlotBytes); }
}  // namespace

FileStorage::~FileStorage() {
  if (fd_ >= 0) ::close(fd_);
}

// A store file this process created holds nothing valid until its first slot is written and
// synced: after a failure there (a full disk) it is removed, not left as an empty or torn file
// that looks like a store.
void FileStorage::discard_if_created() {
  if (!created_) return;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(path_.c_str());
  created_ = false;
}

StorageError FileStorage::read_slot(StorageSlot slot, std::span<std::uint8_t> buffer, std::size_t& bytes_read) {
  bytes_read = 0;
  const int fd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    last_error_ = std::strerror(errno);
    return errno == ENOENT ? StorageError::kMissing : StorageError::kReadFail;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    last_error_ = std::strerror(errno);
    ::close(fd);
    return StorageError::kReadFail;
  }
  if (st.st_size <= offset_of(slot)) {
    ::close(fd);
    return StorageError::kMissing;
  }
  const std::size_t want = std::min(buffer.size(), kSlotBytes);
  while (bytes_read < want) {
    const ssize_t n = ::pread(fd, buffer.data() + bytes_read, want - bytes_read, offset_of(slot) + static_cast<off_t>(bytes_read));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      last_error_ = std::strerror(errno);
      ::close(fd);
      return StorageError::kReadFail;
    }
    if (n == 0) break;  // end of file: a short slot
    bytes_read += static_cast<std::size_t>(n);
  }
  ::close(fd);
  return StorageError::kNone;
}

StorageError FileStorage::write_slot(StorageSlot slot, std::span<const std::uint8_t> image) {
  if (image.size() > kSlotBytes) return StorageError::kTooLarge;
  if (fd_ < 0) {
    created_ = !std::filesystem::exists(path_);
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      last_error_ = std::strerror(errno);
      return StorageError::kWriteFail;
    }
  }
  // The whole region, zero-padded: the file's layout stays fixed whatever was there before.
  std::uint8_t region[kSlotBytes] = {};
  std::memcpy(region, image.data(), image.size());
  std::size_t done = 0;
  while (done < kSlotBytes) {
    const ssize_t n = ::pwrite(fd_, region + done, kSlotBytes - done, offset_of(slot) + static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      last_error_ = n < 0 ? std::strerror(errno) : "no progress writing";
      discard_if_created();
      return StorageError::kWriteFail;
    }
    done += static_cast<std::size_t>(n);
  }
  return StorageError::kNone;
}

StorageError FileStorage::sync(StorageSlot /*slot*/) {
  if (fd_ < 0) {
    last_error_ = "nothing written to sync";
    return StorageError::kSyncFail;
  }
  const int rc = ::fsync(fd_);
  const int saved = errno;
  ::close(fd_);
  fd_ = -1;
  if (rc != 0) {
    last_error_ = std::strerror(saved);
    discard_if_created();
    return StorageError::kSyncFail;
  }
  if (created_) {
    std::filesystem::path folder = std::filesystem::path(path_).parent_path();
    if (folder.empty()) folder = ".";
    const int dir = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir < 0 || ::fsync(dir) != 0) {
      last_error_ = std::strerror(errno);
      if (dir >= 0) ::close(dir);
      return StorageError::kSyncFail;
    }
    ::close(dir);
    created_ = false;
  }
  return StorageError::kNone;
}

}  // namespace strapdown
