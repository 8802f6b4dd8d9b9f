#include "libraries/bounded_file/bounded_file.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace strapdown {

std::optional<std::string> read_bounded_file(const std::string& path, std::size_t max_bytes, const std::string& what,
                                             std::string& error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    error = "cannot read " + what + " '" + path + "': " + std::strerror(errno);
    return std::nullopt;
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    error = what + " '" + path + "' is a folder, not a file";
    return std::nullopt;
  }
  // The size is judged on the bytes read, not on st_size: devices and pipes report 0.
  std::string text;
  char chunk[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n < 0) {
      if (errno == EINTR) continue;
      error = "cannot read " + what + " '" + path + "': " + std::strerror(errno);
      return std::nullopt;
    }
    if (n == 0) break;
    if (text.size() + static_cast<std::size_t>(n) > max_bytes) {
      error = what + " '" + path + "' is larger than " + std::to_string(max_bytes) + " bytes: not a " + what;
      return std::nullopt;
    }
    text.append(chunk, static_cast<std::size_t>(n));
  }
  return text;
}

}  // namespace strapdown
