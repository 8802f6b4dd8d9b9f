// solution.csv rows through to_chars carry exactly the digits the printf format always wrote.
#include "platform/linux/solution_csv_sink.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>

#include <gtest/gtest.h>

using namespace strapdown;

namespace {

std::string published(const AttitudeSolution& s) {
  char* buffer = nullptr;
  std::size_t size = 0;
  std::FILE* f = open_memstream(&buffer, &size);
  {
    SolutionCsvSink sink(f);
    sink.publish(s, NodeStatus{});
  }
  std::fclose(f);
  std::string text(buffer, size);
  std::free(buffer);
  return text.substr(text.find('\n') + 1);
}

std::string printed(const AttitudeSolution& s) {
  char line[8192];
  std::snprintf(line, sizeof line, "%.9f,%.9f,%.9f,%.9f,%.6f,%d,%d,%u,%.4f,%.6f,%.9f,%.6f,%d,%s,%.3f\n",
                to_seconds(s.time_ns), s.heading_mag_deg, s.pitch_deg, s.roll_deg, s.heading_rate_deg_s,
                s.heading_valid ? 1 : 0, s.attitude_valid ? 1 : 0, static_cast<unsigned>(s.flags),
                s.field_strength_G * 1e3, s.dip_deg, s.heading_true_deg, s.declination_deg,
                s.heading_true_valid ? 1 : 0, heading_mode_name(s.heading_mode), s.heading_free_s);
  return line;
}

}  // namespace

TEST(SolutionCsvSink, RowsHaveTheDigitsOfThePrintfFormat) {
  AttitudeSolution s;
  std::uint32_t state = 12345;
  auto uniform = [&] {
    state = state * 1664525u + 1013904223u;
    return static_cast<double>(state) / 4294967296.0;
  };
  for (int i = 0; i < 20000; ++i) {
    s.time_ns = static_cast<TimeNs>(uniform() * 4e15) - 1'000'000'000'000'000;  // +/- weeks, any nanosecond
    s.heading_mag_deg = 360.0 * uniform();
    s.pitch_deg = 180.0 * uniform() - 90.0;
    s.roll_deg = std::ldexp(uniform() - 0.5, static_cast<int>(uniform() * 40) - 20);
    s.heading_rate_deg_s = 1e4 * (uniform() - 0.5);
    s.heading_valid = uniform() < 0.5;
    s.attitude_valid = uniform() < 0.5;
    s.heading_true_valid = uniform() < 0.5;
    s.flags = static_cast<FlagWord>(uniform() * 4294967295.0);
    s.field_strength_G = uniform();
    s.dip_deg = 180.0 * uniform() - 90.0;
    s.heading_true_deg = 360.0 * uniform();
    s.declination_deg = -0.000000499 + 1e-9 * uniform();  // rounds to -0.000000 or 0.000000
    s.heading_mode = static_cast<HeadingMode>(static_cast<int>(uniform() * 4));
    s.heading_free_s = 1e3 * uniform();
    ASSERT_EQ(published(s), printed(s)) << "row " << i;
  }
}

TEST(SolutionCsvSink, NonFiniteAndHugeValuesPrintAsPrintfDoes) {
  AttitudeSolution s;
  s.heading_mag_deg = std::numeric_limits<double>::quiet_NaN();
  s.pitch_deg = -std::numeric_limits<double>::quiet_NaN();
  s.roll_deg = std::numeric_limits<double>::infinity();
  s.heading_rate_deg_s = -std::numeric_limits<double>::infinity();
  s.field_strength_G = 1e305;
  s.dip_deg = -std::numeric_limits<double>::max();
  s.heading_true_deg = 5e-324;
  EXPECT_EQ(published(s), printed(s));
}
