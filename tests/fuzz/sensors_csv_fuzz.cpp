// sensors_csv: arbitrary text through parse_sensors_csv. The first byte picks the tilt sensor
// (bit 0: two-axis) and the reader's buffer (bits 1-7 set: 16 + 4 x those bytes, so that lines
// straddle refills; clear: the default 256 KiB), the rest is the file. Either the file is read completely and the samples'
// time stamps strictly increase, or the error names a line of the file (and what was read up to
// that line still strictly increases).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "platform/linux/sensors_csv.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace strapdown;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const TiltSensorKind kind = (data[0] & 1) != 0 ? TiltSensorKind::kTwoAxis : TiltSensorKind::kAccelerometer;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  const std::size_t buffer_bytes =
      (data[0] >> 1) != 0 ? 16 + 4 * static_cast<std::size_t>(data[0] >> 1) : SensorsCsvReader::kDefaultBufferBytes;
  const SensorsCsv csv = parse_sensors_csv(text, kind, buffer_bytes);

  for (std::size_t i = 1; i < csv.samples.size(); ++i) {
    FUZZ_CHECK(csv.samples[i].time_ns > csv.samples[i - 1].time_ns, "sample %zu at %lld ns after %lld ns", i,
               static_cast<long long>(csv.samples[i].time_ns), static_cast<long long>(csv.samples[i - 1].time_ns));
  }
  if (csv.error.empty()) return 0;

  // "line N..." with 1 <= N <= the number of lines (getline's count: a last line without '\n' counts).
  FUZZ_CHECK(csv.error.rfind("line ", 0) == 0, "error does not name a line: '%s'", csv.error.c_str());
  const char* digits = csv.error.c_str() + 5;
  char* end = nullptr;
  const unsigned long line = std::strtoul(digits, &end, 10);
  FUZZ_CHECK(end != digits && (*end == ':' || *end == ','), "error does not name a line: '%s'", csv.error.c_str());
  std::size_t lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  if (!text.empty() && text.back() != '\n') ++lines;
  FUZZ_CHECK(line >= 1 && line <= std::max<std::size_t>(lines, 1), "error names line %lu of %zu: '%s'", line, lines,
             csv.error.c_str());
  return 0;
}
