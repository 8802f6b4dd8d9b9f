#include "platform/linux/output_file.hpp"

#include <cerrno>
#include <cstring>
#include <unistd.h>

namespace strapdown {

namespace {
constexpr std::size_t kBufferBytes = 1 << 16;
}

OutputFile::~OutputFile() {
  if (file_ != nullptr && !to_stdout_) {
    std::fclose(file_);
    std::remove(tmp_path_.c_str());
  }
}

bool OutputFile::open(const std::string& path, std::string& error) {
  path_ = path;
  if (path == "-") {  // standard output: streamed, so a failure cannot take back what was written
    to_stdout_ = true;
    file_ = stdout;
    buffer_ = std::make_unique<char[]>(kBufferBytes);
    std::setvbuf(file_, buffer_.get(), _IOFBF, kBufferBytes);
    return true;
  }
  tmp_path_ = path + ".tmp";
  file_ = std::fopen(tmp_path_.c_str(), "wb");
  if (file_ == nullptr) {
    error = "cannot write '" + tmp_path_ + "': " + std::strerror(errno);
    return false;
  }
  buffer_ = std::make_unique<char[]>(kBufferBytes);
  std::setvbuf(file_, buffer_.get(), _IOFBF, kBufferBytes);
  return true;
}

bool OutputFile::commit(std::string& error) {
  if (file_ == nullptr) {
    error = "no open output";
    return false;
  }
  if (to_stdout_) {
    const bool flushed = std::fflush(file_) == 0;
    file_ = nullptr;
    if (!flushed) error = std::string("cannot write to standard output: ") + std::strerror(errno);
    return flushed;
  }
  const bool ok = std::fflush(file_) == 0 && fsync(fileno(file_)) == 0;
  const int saved_errno = errno;
  std::fclose(file_);
  file_ = nullptr;
  if (!ok || std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    error = "cannot write '" + path_ + "': " + std::strerror(ok ? errno : saved_errno);
    std::remove(tmp_path_.c_str());
    return false;
  }
  return true;
}

}  // namespace strapdown
