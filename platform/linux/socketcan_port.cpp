#include "platform/linux/socketcan_port.hpp"

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <libsocketcan.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

namespace strapdown {
namespace {

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

constexpr std::int64_t kReopenIntervalNs = 1'000'000'000;
constexpr std::int64_t kRestartIntervalNs = 1'000'000'000;

}  // namespace

SocketCanPort::~SocketCanPort() { close_socket(); }

std::string SocketCanPort::check_interface(const std::string& interface) {
  if (interface.empty() || interface.size() >= IFNAMSIZ) return "'" + interface + "' is not a valid interface name";
  if (if_nametoindex(interface.c_str()) == 0) {
    return "CAN interface '" + interface + "' does not exist (create a virtual one: ip link add dev " + interface +
           " type vcan && ip link set up " + interface + ")";
  }
  // Interface queries work on any socket; an AF_INET datagram socket exists on every kernel.
  const int probe = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (probe < 0) return "";  // cannot ask: let the CAN socket report
  ifreq request{};
  std::strncpy(request.ifr_name, interface.c_str(), IFNAMSIZ - 1);
  std::string problem;
  if (ioctl(probe, SIOCGIFHWADDR, &request) == 0 && request.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    problem = "'" + interface + "' is not a CAN interface";
  } else if (ioctl(probe, SIOCGIFFLAGS, &request) == 0 && (request.ifr_flags & IFF_UP) == 0) {
    problem = "CAN interface '" + interface + "' is down (bring it up: ip link set up " + interface + ")";
  }
  close(probe);
  return problem;
}

bool SocketCanPort::open(const std::string& interface, std::span<const std::uint32_t> receive_ids, bool receive_all,
                         std::string& error) {
  close_socket();
  const std::string problem = check_interface(interface);
  if (!problem.empty()) {
    error = problem;
    return false;
  }
  if (receive_ids.size() > kMaxFilters) {
    error = "too many CAN receive filters";
    return false;
  }
  std::strncpy(interface_, interface.c_str(), sizeof interface_ - 1);
  id_count_ = receive_ids.size();
  for (std::size_t i = 0; i < id_count_; ++i) ids_[i] = receive_ids[i];
  receive_all_ = receive_all;
  return open_socket(error);
}

bool SocketCanPort::open_socket(std::string& error) {
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC | SOCK_NONBLOCK, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    error = std::string("cannot open a CAN socket: ") + std::strerror(e) +
            (e == EAFNOSUPPORT ? " (this kernel has no SocketCAN; use --can-log FILE, or tools/vcan-vm.sh)" : "");
    return false;
  }
  auto fail = [&](const char* what) {
    error = std::string(what) + " on '" + interface_ + "': " + std::strerror(errno);
    close(fd);
    return false;
  };
  // Exact match on 11-bit data frames: the mask includes the EFF and RTR bits.
  std::array<can_filter, kMaxFilters> filters{};
  for (std::size_t i = 0; i < id_count_; ++i) {
    filters[i].can_id = ids_[i] & CAN_SFF_MASK;
    filters[i].can_mask = CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_SFF_MASK;
  }
  if (!receive_all_ &&
      setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, id_count_ ? filters.data() : nullptr,
                 static_cast<socklen_t>(id_count_ * sizeof(can_filter))) != 0) {
    return fail("CAN_RAW_FILTER");
  }
  const can_err_mask_t error_mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_ACK | CAN_ERR_BUSOFF |
                                    CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof error_mask) != 0) {
    return fail("CAN_RAW_ERR_FILTER");
  }
  const int on = 1;
  if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) != 0) return fail("SO_TIMESTAMP");
  if (setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) != 0) return fail("SO_RXQ_OVFL");
  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = static_cast<int>(if_nametoindex(interface_));
  if (address.can_ifindex == 0) {
    error = std::string("CAN interface '") + interface_ + "' does not exist";
    close(fd);
    return false;
  }
  if (bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) return fail("bind");
  fd_ = fd;
  overflow_base_ += overflow_now_;
  overflow_now_ = 0;
  want_reopen_ = false;
  return true;
}

void SocketCanPort::close_socket() {
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
}

void SocketCanPort::lost_interface() {
  close_socket();
  if (!want_reopen_) next_reopen_ns_ = monotonic_ns() + kReopenIntervalNs;
  want_reopen_ = true;
}

void SocketCanPort::maybe_reopen() {
  if (!want_reopen_ || monotonic_ns() < next_reopen_ns_) return;
  next_reopen_ns_ = monotonic_ns() + kReopenIntervalNs;
  // Quiet: an absent interface is expected here, and the counters tell the story.
  if (if_nametoindex(interface_) == 0) return;
  std::string ignored;
  if (open_socket(ignored)) ++counters_.reopen;
}

CanSendResult SocketCanPort::classify_send_errno(int error_number) {
  switch (error_number) {
    case ENOBUFS:
    case EAGAIN:
      return CanSendResult::kDroppedFull;
    default:
      return CanSendResult::kError;
  }
}

bool SocketCanPort::count_error_frame(std::uint32_t can_id, const std::uint8_t* data, CanPortCounters& c) {
  ++c.rx_error_frames;
  if (can_id & CAN_ERR_ACK) ++c.no_ack;
  if ((can_id & CAN_ERR_CRTL) && (data[1] & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE))) ++c.error_passive;
  if (can_id & CAN_ERR_BUSOFF) {
    ++c.bus_off;
    return true;
  }
  return false;
}

CanSendResult SocketCanPort::send(const CanFrame& frame) {
  maybe_reopen();
  if (fd_ < 0) {
    ++counters_.tx_error;
    return CanSendResult::kError;
  }
  can_frame out{};
  out.can_id = (frame.id & kCanExtendedFlag) ? ((frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (frame.id & CAN_SFF_MASK);
  out.can_dlc = frame.dlc > 8 ? 8 : frame.dlc;
  std::memcpy(out.data, frame.data.data(), out.can_dlc);
  const ssize_t written = write(fd_, &out, sizeof out);
  if (written == static_cast<ssize_t>(sizeof out)) {
    ++counters_.tx_frames;
    return CanSendResult::kOk;
  }
  const int e = written < 0 ? errno : EIO;
  const CanSendResult result = classify_send_errno(e);
  if (result == CanSendResult::kDroppedFull) {
    ++counters_.tx_drop_full;
  } else {
    ++counters_.tx_error;
    if (e == ENODEV || e == ENXIO || e == EBADF) lost_interface();
  }
  return result;
}

bool SocketCanPort::receive(CanFrame& out) {
  maybe_reopen();
  if (fd_ < 0) return false;
  // Error frames are consumed here; bound the loop so an error storm cannot hold the frame.
  for (int attempt = 0; attempt < 64; ++attempt) {
    can_frame in{};
    iovec io{&in, sizeof in};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr message{};
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const ssize_t n = recvmsg(fd_, &message, MSG_DONTWAIT);
    if (n < 0) {
      // ENETDOWN is the socket's one-time note that the interface went down: keep the socket.
      if (errno == ENODEV || errno == ENXIO || errno == EBADF) lost_interface();
      return false;
    }
    if (n != static_cast<ssize_t>(sizeof in)) continue;  // not a classic CAN frame
    TimeNs stamp_ns = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMP) {
        timeval tv{};
        std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
        stamp_ns = static_cast<TimeNs>(tv.tv_sec) * kNsPerSecond + static_cast<TimeNs>(tv.tv_usec) * kNsPerUs;
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t dropped = 0;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
        overflow_now_ = dropped;
        counters_.rx_overflow_drops = overflow_base_ + overflow_now_;
      }
    }
    if (in.can_id & CAN_ERR_FLAG) {
      if (count_error_frame(in.can_id, in.data, counters_) && monotonic_ns() >= next_restart_ns_) {
        next_restart_ns_ = monotonic_ns() + kRestartIntervalNs;
        can_do_restart(interface_);  // fails harmlessly where restart-ms does it or we lack rights
      }
      continue;
    }
    if (in.can_id & CAN_RTR_FLAG) continue;  // remote requests carry no data for us
    out.id = (in.can_id & CAN_EFF_FLAG) ? ((in.can_id & CAN_EFF_MASK) | kCanExtendedFlag) : (in.can_id & CAN_SFF_MASK);
    out.dlc = in.can_dlc > 8 ? 8 : in.can_dlc;
    out.data = {};
    std::memcpy(out.data.data(), in.data, out.dlc);
    out.timestamp_ns = stamp_ns;
    ++counters_.rx_frames;
    return true;
  }
  return false;
}

}  // namespace strapdown
