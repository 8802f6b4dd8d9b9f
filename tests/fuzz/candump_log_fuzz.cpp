// candump_log: arbitrary text as a candump -L log file through CandumpLogPort::open_input, and
// each line through parse_candump_line. Either every non-blank line is a classic data frame --
// and then each frame formats back into a line that parses to the same frame, and receive()
// hands them all out in file order -- or open_input fails with an error naming the first bad line.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "platform/linux/candump_log_port.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace strapdown;

namespace {

class FixedClock final : public ClockPort {
 public:
  TimeNs now_ns() override { return now; }
  void sleep_until_ns(TimeNs t_ns) override { now = t_ns; }
  TimeNs now = 0;
};

bool blank(std::string_view s) { return s.find_first_not_of(" \t\r\n") == std::string_view::npos; }

const std::string& input_path() {
  static const std::string path = std::string(::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp") + "/strapdown-candump-fuzz-" + std::to_string(::getpid()) + ".log";
  return path;
}


bool same_frame(const CanFrame& a, const CanFrame& b) {
  return a.id == b.id && a.dlc == b.dlc && a.data == b.data && a.timestamp_ns == b.timestamp_ns;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);

  // The same lines as the file reader sees them (getline on '\n').
  std::vector<CanFrame> expected;
  std::size_t first_bad_line = 0;
  std::size_t number = 0;
  for (std::size_t start = 0; start < text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + start, end - start);
    start = end + 1;
    ++number;
    if (blank(line)) continue;
    CanFrame f;
    std::string_view iface;
    if (!parse_candump_line(line, f, &iface)) {
      if (first_bad_line == 0) first_bad_line = number;
      continue;
    }
    FUZZ_CHECK(f.dlc <= 8, "dlc %u", f.dlc);
    FUZZ_CHECK(f.timestamp_ns >= 0, "negative time stamp %lld", static_cast<long long>(f.timestamp_ns));
    if ((f.id & kCanExtendedFlag) != 0) {
      FUZZ_CHECK((f.id & ~kCanExtendedFlag) <= 0x1FFF'FFFFu, "extended id %x", f.id);
    } else {
      FUZZ_CHECK(f.id <= kCanStandardMask, "standard id %x", f.id);
    }
    for (std::size_t i = f.dlc; i < f.data.size(); ++i) FUZZ_CHECK(f.data[i] == 0, "byte %zu past dlc set", i);
    // Format and parse again: the same frame, to the microsecond the format keeps.
    char out[96];
    const std::size_t n = format_candump_line(f, f.timestamp_ns, "can0", out, sizeof out);
    FUZZ_CHECK(n > 0, "frame does not format");
    CanFrame g;
    FUZZ_CHECK(parse_candump_line(std::string_view(out, n), g), "formatted line does not parse: %s", out);
    CanFrame f_us = f;
    f_us.timestamp_ns = f.timestamp_ns / kNsPerUs * kNsPerUs;
    FUZZ_CHECK(same_frame(f_us, g), "round trip differs: %s", out);
    if (first_bad_line == 0) expected.push_back(f);
  }

  {
    std::FILE* file = std::fopen(input_path().c_str(), "wb");
    if (file == nullptr) return 0;
    std::fwrite(text.data(), 1, text.size(), file);
    std::fclose(file);
  }
  FixedClock clock;
  CandumpLogPort port(&clock);
  std::string error;
  const bool ok = port.open_input(input_path(), error);
  if (first_bad_line != 0) {
    FUZZ_CHECK(!ok, "line %zu does not parse, but the file was accepted", first_bad_line);
    const std::string want = "line " + std::to_string(first_bad_line) + ":";
    FUZZ_CHECK(error.find(want) != std::string::npos, "error '%s' does not name line %zu", error.c_str(),
               first_bad_line);
    return 0;
  }
  FUZZ_CHECK(ok, "every line parses, but the file was rejected: %s", error.c_str());
  // The first receive() starts the replay clock and delivers the first frame; with the clock far
  // past every offset the rest come out, in file order, once each.
  CanFrame got;
  std::size_t i = 0;
  if (!expected.empty()) {
    FUZZ_CHECK(port.receive(got), "first frame not delivered at once");
    FUZZ_CHECK(same_frame(got, expected[0]), "first frame differs");
    i = 1;
  }
  clock.now = INT64_MAX;
  while (port.receive(got)) {
    FUZZ_CHECK(i < expected.size(), "more frames than lines");
    FUZZ_CHECK(same_frame(got, expected[i]), "frame %zu differs", i);
    ++i;
  }
  FUZZ_CHECK(i == expected.size(), "%zu of %zu frames delivered", i, expected.size());
  FUZZ_CHECK(port.counters().rx_frames == expected.size(), "rx_frames counter");
  return 0;
}
