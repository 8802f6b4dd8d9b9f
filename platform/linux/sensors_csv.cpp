#include "platform/linux/sensors_csv.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>

namespace strapdown {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

constexpr double kMaxTime_s = 9e9;  // int64 nanoseconds reach 9.22e9 s

bool parse_number(std::string_view cell, double& out) {
  if (cell.empty()) return false;
  if (cell.front() == '+') cell.remove_prefix(1);
  const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), out);
  return ec == std::errc() && end == cell.data() + cell.size();
}

}  // namespace

SensorsCsv parse_sensors_csv(const std::string& text, TiltSensorKind tilt_sensor) {
  SensorsCsv result;
  const bool two_axis = tilt_sensor == TiltSensorKind::kTwoAxis;
  std::vector<std::string> required = {"time_s", "mag_x_G", "mag_y_G", "mag_z_G", "temp_C"};
  if (two_axis) {
    required.insert(required.end(), {"tilt_pitch_deg", "tilt_roll_deg"});
  } else {
    required.insert(required.end(), {"acc_x_g", "acc_y_g", "acc_z_g"});
  }
  std::vector<int> index(required.size(), -1);

  std::istringstream in(text);
  std::string line;
  std::size_t line_number = 0;
  std::size_t columns = 0;
  bool have_header = false;
  TimeNs last_time_ns = 0;
  bool have_sample = false;
  while (std::getline(in, line)) {
    ++line_number;
    if (trim(line).empty()) continue;  // blank lines (e.g. a trailing newline) carry nothing
    const std::vector<std::string_view> cells = split(line);
    if (!have_header) {
      for (std::size_t c = 0; c < cells.size(); ++c) {
        for (std::size_t r = 0; r < required.size(); ++r) {
          if (cells[c] == required[r]) index[r] = static_cast<int>(c);
        }
      }
      for (std::size_t r = 0; r < required.size(); ++r) {
        if (index[r] < 0) {
          result.error = "line " + std::to_string(line_number) + ": missing required column '" + required[r] + "'";
          return result;
        }
      }
      columns = cells.size();
      have_header = true;
      continue;
    }
    if (cells.size() < columns) {
      result.error = "line " + std::to_string(line_number) + ": short row: " + std::to_string(cells.size()) +
                     " cells, the header has " + std::to_string(columns);
      return result;
    }
    std::array<double, 8> v{};
    for (std::size_t r = 0; r < required.size(); ++r) {
      const std::string_view cell = cells[static_cast<std::size_t>(index[r])];
      if (!parse_number(cell, v[r])) {
        result.error = "line " + std::to_string(line_number) + ", column '" + required[r] +
                       "': not a number: '" + std::string(cell) + "'";
        return result;
      }
    }
    // Time stamps become integer nanoseconds: beyond +/-9e9 s they do not fit an int64, and two
    // stamps closer than a nanosecond would become equal.
    if (!std::isfinite(v[0]) || std::fabs(v[0]) > kMaxTime_s) {
      result.error = "line " + std::to_string(line_number) + ", column 'time_s': time stamp " +
                     std::string(cells[static_cast<std::size_t>(index[0])]) + " is out of range (|t| <= 9e9 s)";
      return result;
    }
    const TimeNs time_ns = from_seconds(v[0]);
    if (have_sample && time_ns <= last_time_ns) {
      result.error = "line " + std::to_string(line_number) + ", column 'time_s': time stamp " +
                     std::string(cells[static_cast<std::size_t>(index[0])]) + " does not increase";
      return result;
    }
    last_time_ns = time_ns;
    have_sample = true;
    SensorSample s;
    s.time_ns = time_ns;
    s.mag_G = {v[1], v[2], v[3]};
    s.temp_C = v[4];
    if (two_axis) {
      s.tilt_pitch_deg = v[5];
      s.tilt_roll_deg = v[6];
    } else {
      s.acc_g = {v[5], v[6], v[7]};
    }
    result.samples.push_back(s);
  }
  if (!have_header) result.error = "line 1: empty file, expected a header row";
  return result;
}

SensorsCsv read_sensors_csv(const std::string& path, TiltSensorKind tilt_sensor) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    SensorsCsv result;
    result.error = "cannot read '" + path + "'";
    return result;
  }
  std::ostringstream text;
  text << in.rdbuf();
  SensorsCsv result = parse_sensors_csv(text.str(), tilt_sensor);
  if (!result.error.empty()) result.error = path + ": " + result.error;
  return result;
}

SensorsCsvWriter::SensorsCsvWriter(std::FILE* out) : out_(out) {
  std::fputs("time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,tilt_pitch_deg,tilt_roll_deg,flags\n", out_);
}

void SensorsCsvWriter::write(const SensorSample& s) {
  // %.17g: the reader gets back the very same doubles (replay must be bit-exact).
  std::fprintf(out_, "%.9f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%u\n", to_seconds(s.time_ns),
               s.mag_G.x(), s.mag_G.y(), s.mag_G.z(), s.acc_g.x(), s.acc_g.y(), s.acc_g.z(), s.temp_C,
               s.tilt_pitch_deg, s.tilt_roll_deg, static_cast<unsigned>(s.flags));
}

}  // namespace strapdown
