// SocketCAN CAN_RAW port: the node's one socket, in one small RAII class.
//
// open() checks the interface by name and says plainly what is wrong (missing, not CAN, down,
// no SocketCAN in this kernel). The socket then receives exactly the IDs the node consumes
// (CAN_RAW_FILTER, exact 11-bit match) plus error frames (CAN_RAW_ERR_FILTER), which are counted
// (bus-off, error passive, no ACK) and never returned as data; kernel receive time stamps come
// from SO_TIMESTAMP and kernel queue drops from SO_RXQ_OVFL. Writes never block: ENOBUFS/EAGAIN
// (TX queue full) drop the frame and count it; the next period sends the newest value.
//
// Survival: an interface taken down (ENETDOWN) keeps the socket; sends fail and are counted and
// resume by themselves when it comes up. An interface that disappears (ENODEV/ENXIO) is
// re-opened by name at most once a second. On bus-off the port asks for a controller restart
// through libsocketcan (works where the interface has no restart-ms and we may administer it).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>

#include "interfaces/can_port.hpp"

namespace strapdown {

class SocketCanPort final : public CanPort {
 public:
  // CAN-FIX: 255 node-specific channels and the true airspeed, 256 (CAN_RAW_FILTER_MAX is 512).
  static constexpr std::size_t kMaxFilters = 264;

  SocketCanPort() = default;
  ~SocketCanPort() override;
  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;

  // receive_ids: the standard IDs the node consumes (empty and !receive_all: send only).
  bool open(const std::string& interface, std::span<const std::uint32_t> receive_ids, bool receive_all,
            std::string& error);
  CanSendResult send(const CanFrame& frame) override;
  bool receive(CanFrame& out) override;
  CanPortCounters counters() const override { return counters_; }
  bool is_open() const { return fd_ >= 0; }

  // Pure helpers, public so that the error paths are testable without a CAN kernel.
  static CanSendResult classify_send_errno(int error_number);
  // Counts one error frame (can_id with CAN_ERR_FLAG, data = the 8 error bytes). True on bus-off.
  static bool count_error_frame(std::uint32_t can_id, const std::uint8_t* data, CanPortCounters& counters);
  // The reason an interface cannot be used, or "" when it looks like an up CAN interface.
  static std::string check_interface(const std::string& interface);

 private:
  bool open_socket(std::string& error);
  void close_socket();
  void lost_interface();
  void maybe_reopen();

  int fd_ = -1;
  char interface_[16] = {};
  std::array<std::uint32_t, kMaxFilters> ids_{};
  std::size_t id_count_ = 0;
  bool receive_all_ = false;
  bool want_reopen_ = false;
  std::int64_t next_reopen_ns_ = 0;
  std::int64_t next_restart_ns_ = 0;
  std::uint32_t overflow_base_ = 0;   // drops counted by earlier sockets (re-open restarts the count)
  std::uint32_t overflow_now_ = 0;
  CanPortCounters counters_{};
};

}  // namespace strapdown
