// CAN port: what the node needs from a CAN controller. Linux implements it with a SocketCAN
// CAN_RAW socket (platform/linux/socketcan_port) or a candump-format log file where there is no
// bus (platform/linux/candump_log_port); tests implement it in memory.
//
// Both directions are non-blocking: the cyclic executive must never wait on the bus. A frame
// that cannot be queued is dropped and counted, and the next period sends the newest value
// (a stale value queued behind a full TX queue is worth less than a fresh one later).
#pragma once

#include <array>
#include <cstdint>

#include "interfaces/clock_port.hpp"

namespace strapdown {

struct CanFrame {
  std::uint32_t id = 0;        // 11-bit identifier (29-bit with kCanExtendedFlag)
  std::uint8_t dlc = 0;        // 0..8 data bytes
  std::array<std::uint8_t, 8> data{};
  TimeNs timestamp_ns = 0;     // receive: kernel time stamp (CLOCK_REALTIME ns) when known
};

inline constexpr std::uint32_t kCanExtendedFlag = 0x8000'0000u;  // same bit as CAN_EFF_FLAG
inline constexpr std::uint32_t kCanStandardMask = 0x7FFu;

enum class CanSendResult : std::uint8_t {
  kOk,
  kDroppedFull,  // TX queue full (ENOBUFS / EAGAIN): dropped, counted, newest value next time
  kError,        // interface down, gone, or another error: dropped and counted
};

// Counters only grow; a status frame reports them.
struct CanPortCounters {
  std::uint32_t tx_frames = 0;
  std::uint32_t tx_drop_full = 0;      // kDroppedFull results
  std::uint32_t tx_error = 0;          // kError results
  std::uint32_t rx_frames = 0;
  std::uint32_t rx_error_frames = 0;   // every CAN error frame received
  std::uint32_t rx_overflow_drops = 0; // frames the kernel dropped for a full socket queue
  std::uint32_t bus_off = 0;           // bus-off events
  std::uint32_t error_passive = 0;     // controller went error passive (RX or TX)
  std::uint32_t no_ack = 0;            // transmissions nobody acknowledged
  std::uint32_t reopen = 0;            // the port re-opened a vanished interface
};

class CanPort {
 public:
  virtual ~CanPort() = default;
  virtual CanSendResult send(const CanFrame& frame) = 0;
  // The next received data frame, if any; false at once when there is none. Error frames are
  // consumed and counted inside the port, never returned.
  virtual bool receive(CanFrame& out) = 0;
  virtual CanPortCounters counters() const = 0;
};

}  // namespace strapdown
