#include "platform/linux/output_file.hpp"

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <sys/random.h>
#include <unistd.h>

namespace strapdown {

namespace {

constexpr std::size_t kBufferBytes = 1 << 16;
constexpr int kNameAttempts = 100;

std::string folder_of(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string base_of(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// ".NAME.<12 random hex>.tmp" in the target's folder: hidden, unique, and never an existing entry
// (the callers create it with O_EXCL or linkat, which both refuse an existing name, link or not).
std::string unique_name(const std::string& folder, const std::string& base) {
  std::uint64_t bits = 0;
  if (getrandom(&bits, sizeof bits, GRND_NONBLOCK) != static_cast<ssize_t>(sizeof bits)) {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    bits = static_cast<std::uint64_t>(t.tv_nsec) * 6364136223846793005u ^ static_cast<std::uint64_t>(getpid()) << 20 ^
           static_cast<std::uint64_t>(t.tv_sec);
  }
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "%012llx", static_cast<unsigned long long>(bits & 0xffffffffffffull));
  return folder + "/." + base + "." + suffix + ".tmp";
}

std::string describe(const std::string& path, int error_number) { return "cannot write '" + path + "': " + std::strerror(error_number); }

bool identity(const std::string& path, int dash_fd, struct stat& st) {
  return path == "-" ? ::fstat(dash_fd, &st) == 0 : ::stat(path.c_str(), &st) == 0;
}

}  // namespace

bool same_regular_file(const std::string& input, const std::string& output) {
  struct stat a {}, b {};
  if (!identity(input, STDIN_FILENO, a) || !identity(output, STDOUT_FILENO, b)) return false;
  return S_ISREG(a.st_mode) && S_ISREG(b.st_mode) && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

bool same_output(const std::string& a, const std::string& b) {
  if (a == "-" || b == "-") return a == b;
  struct stat sa {}, sb {};
  const bool a_exists = ::stat(a.c_str(), &sa) == 0, b_exists = ::stat(b.c_str(), &sb) == 0;
  if (a_exists && b_exists) return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  if (a_exists || b_exists) return false;
  // Neither exists yet: the same name in the same folder.
  struct stat fa {}, fb {};
  if (::stat(folder_of(a).c_str(), &fa) != 0 || ::stat(folder_of(b).c_str(), &fb) != 0) return false;
  return fa.st_dev == fb.st_dev && fa.st_ino == fb.st_ino && base_of(a) == base_of(b);
}

OutputFile::~OutputFile() { abandon(); }

void OutputFile::abandon() {
  if (file_ != nullptr && kind_ != Kind::kStdout) std::fclose(file_);
  if (file_ != nullptr && kind_ == Kind::kStdout) std::fflush(file_);
  file_ = nullptr;
  if (!tmp_path_.empty()) ::unlink(tmp_path_.c_str());
  tmp_path_.clear();
  kind_ = Kind::kNone;
}

bool OutputFile::open(const std::string& path, std::string& error) {
  abandon();
  finished_ = false;
  buffer_ = std::make_unique<char[]>(kBufferBytes);
  if (path == "-") {
    kind_ = Kind::kStdout;
    path_ = "standard output";
    file_ = stdout;
    std::setvbuf(file_, buffer_.get(), _IOFBF, kBufferBytes);
    return true;
  }
  path_ = path;
  struct stat link {};
  if (::lstat(path.c_str(), &link) == 0 && S_ISLNK(link.st_mode)) {
    // The user named a link: the file it names is the output (as `>` would write it).
    char resolved[PATH_MAX];
    if (::realpath(path.c_str(), resolved) == nullptr) {
      error = "cannot write '" + path + "': a symbolic link to nothing that exists (" + std::strerror(errno) + ")";
      return false;
    }
    path_ = resolved;
  }
  struct stat target {};
  const bool exists = ::stat(path_.c_str(), &target) == 0;
  int fd = -1;
  if (exists && !S_ISREG(target.st_mode)) {
    if (S_ISDIR(target.st_mode)) {
      error = "cannot write '" + path + "': it is a directory";
      return false;
    }
    if (S_ISBLK(target.st_mode)) {
      error = "cannot write '" + path + "': a block device (a disk): refused";
      return false;
    }
    // A device, a fifo, a socket: written in place, never replaced by a plain file.
    fd = ::open(path_.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) {
      error = describe(path, errno);
      return false;
    }
    kind_ = Kind::kInPlace;
  } else {
    folder_ = folder_of(path_);
    fd = temporary_ == Temporary::kUnnamed ? ::open(folder_.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666) : -1;
    if (fd >= 0) {
      kind_ = Kind::kUnnamedTemporary;
    } else if (temporary_ == Temporary::kNamed || errno == EOPNOTSUPP || errno == EISDIR || errno == EINVAL) {
      for (int attempt = 0; attempt < kNameAttempts && fd < 0; ++attempt) {
        tmp_path_ = unique_name(folder_, base_of(path_));
        fd = ::open(tmp_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
        if (fd < 0 && errno != EEXIST) break;
      }
      if (fd < 0) {
        error = describe(tmp_path_, errno);
        tmp_path_.clear();
        return false;
      }
      kind_ = Kind::kNamedTemporary;
    } else {
      error = describe(path, errno);
      return false;
    }
    if (exists) {
      // Replacing a file keeps what it was: its permissions and (when we may) its owner.
      if (::geteuid() == 0 && ::fchown(fd, target.st_uid, target.st_gid) != 0) {
        // not fatal: the file is then root's, as any file root creates
      }
      if (::fchmod(fd, target.st_mode & 07777) != 0) {
        // not fatal either: the umask's mode then
      }
    }
  }
  file_ = ::fdopen(fd, "wb");
  if (file_ == nullptr) {
    error = describe(path, errno);
    ::close(fd);
    abandon();
    return false;
  }
  std::setvbuf(file_, buffer_.get(), _IOFBF, kBufferBytes);
  return true;
}

bool OutputFile::finish(std::string& error) {
  if (file_ == nullptr) {
    error = "no open output";
    return false;
  }
  bool ok = std::fflush(file_) == 0 && std::ferror(file_) == 0;
  if (ok && (kind_ == Kind::kUnnamedTemporary || kind_ == Kind::kNamedTemporary)) ok = ::fsync(fileno(file_)) == 0;
  if (!ok) {
    error = describe(path_, errno != 0 ? errno : EIO);
    abandon();
    return false;
  }
  finished_ = true;
  return true;
}

bool OutputFile::publish(std::string& error) {
  if (file_ == nullptr || !finished_) {
    error = "output '" + path_ + "' not finished";
    return false;
  }
  if (kind_ == Kind::kStdout || kind_ == Kind::kInPlace) {
    const bool ok = kind_ == Kind::kStdout || std::fclose(file_) == 0;
    file_ = nullptr;
    kind_ = Kind::kNone;
    if (!ok) error = describe(path_, errno);
    return ok;
  }
  if (kind_ == Kind::kUnnamedTemporary) {
    // Name the unnamed file: a fresh name (linkat creates, never follows or replaces), then rename.
    const std::string proc = "/proc/self/fd/" + std::to_string(fileno(file_));
    int rc = -1;
    for (int attempt = 0; attempt < kNameAttempts && rc != 0; ++attempt) {
      tmp_path_ = unique_name(folder_, base_of(path_));
      rc = ::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, tmp_path_.c_str(), AT_SYMLINK_FOLLOW);
      if (rc != 0 && errno == ENOENT) rc = ::linkat(fileno(file_), "", AT_FDCWD, tmp_path_.c_str(), AT_EMPTY_PATH);
      if (rc != 0 && errno != EEXIST) break;
    }
    if (rc != 0) {
      const int saved = errno;
      tmp_path_.clear();
      error = describe(path_, saved);
      abandon();
      return false;
    }
  }
  if (::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    error = describe(path_, errno);
    abandon();
    return false;
  }
  tmp_path_.clear();
  std::fclose(file_);
  file_ = nullptr;
  kind_ = Kind::kNone;
  // The new name itself must survive a power cut, not only the data.
  const int folder = ::open(folder_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (folder >= 0) {
    ::fsync(folder);
    ::close(folder);
  }
  return true;
}

}  // namespace strapdown
