#include "platform/linux/systemd_notifier.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

namespace strapdown {
namespace {

// A decimal without sign or trailing characters; false otherwise (as systemd's own parser).
bool parse_unsigned(const char* text, std::uint64_t& value) {
  if (text == nullptr || *text < '0' || *text > '9') return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0') return false;
  value = v;
  return true;
}

}  // namespace

SystemdNotifier::SystemdNotifier() {
  const char* socket_name = std::getenv("NOTIFY_SOCKET");
  supervised_ = socket_name != nullptr && socket_name[0] != '\0';
  if (supervised_) {
    const std::size_t length = std::strlen(socket_name);
    // A path, or '@' for the abstract namespace (a leading NUL, the name not NUL-terminated).
    if ((socket_name[0] == '/' || socket_name[0] == '@') && length < sizeof address_.sun_path) {
      address_.sun_family = AF_UNIX;
      std::memcpy(address_.sun_path, socket_name, length);
      if (socket_name[0] == '@') address_.sun_path[0] = '\0';
      address_size_ = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + length + (socket_name[0] == '@' ? 0 : 1));
      // Blocking, as libsystemd's sd_notify: systemd reads at once, and a supervisor that
      // stopped reading stalls the loop, whose watchdog then restarts the node (docs/service.md).
      fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    }
  }
  // Enabled only when WATCHDOG_USEC is a positive number and WATCHDOG_PID, if set, is this process.
  std::uint64_t watchdog_us = 0;
  std::uint64_t watchdog_pid = 0;
  const char* pid_text = std::getenv("WATCHDOG_PID");
  const bool for_us = pid_text == nullptr ||
                      (parse_unsigned(pid_text, watchdog_pid) && watchdog_pid == static_cast<std::uint64_t>(getpid()));
  if (for_us && parse_unsigned(std::getenv("WATCHDOG_USEC"), watchdog_us) && watchdog_us > 0) {
    // Half the timeout, as sd_watchdog_enabled(3) recommends: one late keep-alive is not a restart.
    keep_alive_interval_ns_ = static_cast<TimeNs>(watchdog_us) * kNsPerUs / 2;
  }
}

SystemdNotifier::~SystemdNotifier() {
  if (fd_ >= 0) ::close(fd_);
}

void SystemdNotifier::send(const char* state, unsigned& counter) {
  if (!supervised_) return;
  if (fd_ >= 0 &&
      ::sendto(fd_, state, std::strlen(state), MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&address_),
               address_size_) >= 0) {
    ++counter;
  } else {
    ++send_errors_;
  }
}

void SystemdNotifier::ready() { send("READY=1", ready_sent_); }
void SystemdNotifier::keep_alive() { send("WATCHDOG=1", keep_alives_sent_); }
void SystemdNotifier::stopping() {
  unsigned ignored = 0;
  send("STOPPING=1", ignored);
}

}  // namespace strapdown
