// A CAN port on files in candump's log format, for machines without a CAN interface:
//
//   (1436509052.249713) vcan0 137#0102000740B00000
//
// Sent frames are written as such lines (replayable with `canplayer -I FILE`, readable by
// `strapdown monitor -` and by python-can); the time stamp is CLOCK_REALTIME like candump's,
// or a given clock. Received frames come from another such file, each delivered once its time
// offset from the file's first line has elapsed since the first receive() call.
// The output goes through a stdio buffer set up at open, line-buffered so a reader following
// the file sees whole lines; sending allocates nothing. A line the file system refuses (a full
// disk, an I/O error) is a lost frame: counted as a send error (tx_error), and the first errno
// kept, so the run can say the log is incomplete and why.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "interfaces/can_port.hpp"

namespace strapdown {

// One line -> frame (time stamp in ns; RTR and CAN FD lines are rejected). False: not a frame.
bool parse_candump_line(std::string_view line, CanFrame& frame, std::string_view* interface = nullptr);
// Frame -> one line with a trailing newline; returns its length (0 if `size` is too small).
std::size_t format_candump_line(const CanFrame& frame, TimeNs realtime_ns, std::string_view interface, char* out,
                                std::size_t size);

class CandumpLogPort final : public CanPort {
 public:
  explicit CandumpLogPort(ClockPort* clock = nullptr);  // nullptr: CLOCK_REALTIME
  ~CandumpLogPort() override;
  CandumpLogPort(const CandumpLogPort&) = delete;
  CandumpLogPort& operator=(const CandumpLogPort&) = delete;

  // path "-": standard output. interface: the name written in each line.
  bool open_output(const std::string& path, const std::string& interface, std::string& error);
  // Frames to receive (all parsed now, at start-up). Unparsable lines are an error naming the line.
  bool open_input(const std::string& path, std::string& error);

  CanSendResult send(const CanFrame& frame) override;
  bool receive(CanFrame& out) override;
  CanPortCounters counters() const override { return counters_; }
  // Writes out what is buffered; false (and counted in write_errors()) if the file refuses it.
  bool flush();
  // Lines of the output log that were not written (each also a tx_error), and the first reason.
  std::uint32_t write_errors() const { return write_errors_; }
  int first_write_errno() const { return first_write_errno_; }

 private:
  TimeNs now_ns();
  void count_write_error(int error_number);
  ClockPort* clock_;
  std::FILE* out_ = nullptr;
  bool owns_out_ = false;
  std::unique_ptr<char[]> buffer_;
  char interface_[32] = "can0";
  std::vector<CanFrame> input_;
  std::size_t next_input_ = 0;
  bool input_started_ = false;
  TimeNs input_start_ns_ = 0;
  CanPortCounters counters_{};
  std::uint32_t write_errors_ = 0;
  int first_write_errno_ = 0;
};

}  // namespace strapdown
