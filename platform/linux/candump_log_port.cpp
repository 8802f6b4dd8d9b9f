#include "platform/linux/candump_log_port.hpp"

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>

namespace strapdown {
namespace {

constexpr std::size_t kBufferBytes = 1 << 16;

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n')) s.remove_suffix(1);
  return s;
}

}  // namespace

bool parse_candump_line(std::string_view line, CanFrame& frame, std::string_view* interface) {
  line = trim(line);
  if (line.size() < 4 || line.front() != '(') return false;
  const std::size_t close = line.find(')');
  if (close == std::string_view::npos) return false;
  // "(sec.usec)": whole seconds and exactly the digits given after the point.
  const std::string_view stamp = line.substr(1, close - 1);
  const std::size_t dot = stamp.find('.');
  if (dot == std::string_view::npos || dot == 0) return false;
  TimeNs seconds = 0, fraction_ns = 0, scale = kNsPerSecond;
  // Seconds beyond 9e9 (year 2255) would overflow int64 nanoseconds: not a log we wrote.
  constexpr TimeNs kMaxSeconds = 9'000'000'000;
  for (char c : stamp.substr(0, dot)) {
    if (c < '0' || c > '9') return false;
    seconds = seconds * 10 + (c - '0');
    if (seconds > kMaxSeconds) return false;
  }
  for (char c : stamp.substr(dot + 1)) {
    if (c < '0' || c > '9') return false;
    scale /= 10;
    fraction_ns += (c - '0') * scale;
  }
  std::string_view rest = trim(line.substr(close + 1));
  const std::size_t space = rest.find_first_of(" \t");
  if (space == std::string_view::npos) return false;
  if (interface != nullptr) *interface = rest.substr(0, space);
  rest = trim(rest.substr(space + 1));
  const std::size_t hash = rest.find('#');
  if (hash == std::string_view::npos || hash == 0) return false;
  const std::string_view id_text = rest.substr(0, hash);
  std::string_view data_text = rest.substr(hash + 1);
  if (!data_text.empty() && (data_text.front() == '#' || data_text.front() == 'R' || data_text.front() == 'r')) {
    return false;  // CAN FD or remote request
  }
  if (id_text.size() != 3 && id_text.size() != 8) return false;
  std::uint32_t id = 0;
  for (char c : id_text) {
    const int v = hex_value(c);
    if (v < 0) return false;
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  if (id_text.size() == 3) {
    if (id > kCanStandardMask) return false;
  } else {
    if (id > 0x1FFF'FFFFu) return false;
    id |= kCanExtendedFlag;
  }
  if (data_text.size() % 2 != 0 || data_text.size() > 16) return false;
  CanFrame f;
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(data_text.size() / 2);
  for (std::size_t i = 0; i < f.dlc; ++i) {
    const int hi = hex_value(data_text[2 * i]), lo = hex_value(data_text[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    f.data[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  f.timestamp_ns = seconds * kNsPerSecond + fraction_ns;
  frame = f;
  return true;
}

std::size_t format_candump_line(const CanFrame& frame, TimeNs realtime_ns, std::string_view interface, char* out,
                                std::size_t size) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  const long long seconds = realtime_ns / kNsPerSecond;
  const long long micros = (realtime_ns % kNsPerSecond) / kNsPerUs;
  int n = std::snprintf(out, size, "(%lld.%06lld) %.*s ", seconds, micros, static_cast<int>(interface.size()),
                        interface.data());
  if (n < 0 || static_cast<std::size_t>(n) + 8 + 1 + 16 + 2 > size) return 0;
  auto pos = static_cast<std::size_t>(n);
  const bool extended = (frame.id & kCanExtendedFlag) != 0;
  const std::uint32_t id = extended ? (frame.id & 0x1FFF'FFFFu) : (frame.id & kCanStandardMask);
  for (int digit = extended ? 7 : 2; digit >= 0; --digit) out[pos++] = kHex[(id >> (4 * digit)) & 0xFu];
  out[pos++] = '#';
  const std::uint8_t dlc = frame.dlc > 8 ? 8 : frame.dlc;
  for (std::uint8_t i = 0; i < dlc; ++i) {
    out[pos++] = kHex[frame.data[i] >> 4];
    out[pos++] = kHex[frame.data[i] & 0xFu];
  }
  out[pos++] = '\n';
  out[pos] = '\0';
  return pos;
}

CandumpLogPort::CandumpLogPort(ClockPort* clock) : clock_(clock) {}

CandumpLogPort::~CandumpLogPort() {
  if (out_ != nullptr) {
    flush();
    if (owns_out_) std::fclose(out_);
  }
}

void CandumpLogPort::count_write_error(int error_number) {
  ++write_errors_;
  if (first_write_errno_ == 0) first_write_errno_ = error_number != 0 ? error_number : EIO;
  // stdio keeps the error flag set; clearing it lets the next line be judged on its own (a disk
  // that frees space again takes the following lines).
  std::clearerr(out_);
}

TimeNs CandumpLogPort::now_ns() {
  if (clock_ != nullptr) return clock_->now_ns();
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

bool CandumpLogPort::open_output(const std::string& path, const std::string& interface, std::string& error) {
  if (path == "-") {
    out_ = stdout;
    owns_out_ = false;
  } else {
    out_ = std::fopen(path.c_str(), "w");
    if (out_ == nullptr) {
      error = "cannot write CAN log '" + path + "': " + std::strerror(errno);
      return false;
    }
    owns_out_ = true;
  }
  buffer_ = std::make_unique<char[]>(kBufferBytes);
  std::setvbuf(out_, buffer_.get(), _IOLBF, kBufferBytes);
  std::strncpy(interface_, interface.c_str(), sizeof interface_ - 1);
  return true;
}

bool CandumpLogPort::open_input(const std::string& path, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = "cannot read CAN log '" + path + "'";
    return false;
  }
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (trim(line).empty()) continue;
    CanFrame frame;
    if (!parse_candump_line(line, frame)) {
      error = "CAN log '" + path + "' line " + std::to_string(number) + ": not a candump log line";
      return false;
    }
    input_.push_back(frame);
  }
  return true;
}

CanSendResult CandumpLogPort::send(const CanFrame& frame) {
  if (out_ == nullptr) {
    ++counters_.tx_error;
    return CanSendResult::kError;
  }
  char line[96];
  const std::size_t n = format_candump_line(frame, now_ns(), interface_, line, sizeof line);
  if (n == 0) {
    ++counters_.tx_error;
    return CanSendResult::kError;
  }
  // Line-buffered: the newline makes stdio write the line now. glibc's fwrite still returns n when
  // that write fails (the line was taken into the buffer, then discarded), so the error flag is
  // what tells a lost line.
  errno = 0;
  if (std::fwrite(line, 1, n, out_) != n || std::ferror(out_) != 0) {
    count_write_error(errno);
    ++counters_.tx_error;
    return CanSendResult::kError;
  }
  ++counters_.tx_frames;
  return CanSendResult::kOk;
}

bool CandumpLogPort::receive(CanFrame& out) {
  if (next_input_ >= input_.size()) return false;
  const TimeNs now = now_ns();
  if (!input_started_) {
    input_started_ = true;
    input_start_ns_ = now;
  }
  const CanFrame& next = input_[next_input_];
  if (next.timestamp_ns - input_.front().timestamp_ns > now - input_start_ns_) return false;
  out = next;
  ++next_input_;
  ++counters_.rx_frames;
  return true;
}

bool CandumpLogPort::flush() {
  if (out_ == nullptr) return true;
  errno = 0;
  if (std::fflush(out_) != 0 || std::ferror(out_) != 0) {
    count_write_error(errno);
    return false;
  }
  return true;
}

}  // namespace strapdown
