#include "platform/linux/sensors_csv.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "platform/linux/text_line.hpp"

namespace strapdown {

// The known columns. Adding an optional column is one line here.
const SensorsCsvColumn kSensorsCsvColumns[] = {
    {"time_s", ColumnNeed::kAlways, nullptr},  // time is checked and converted by the reader itself
    {"mag_x_G", ColumnNeed::kAlways, [](SensorSample& s, double v) { s.mag_G.x() = v; }},
    {"mag_y_G", ColumnNeed::kAlways, [](SensorSample& s, double v) { s.mag_G.y() = v; }},
    {"mag_z_G", ColumnNeed::kAlways, [](SensorSample& s, double v) { s.mag_G.z() = v; }},
    {"temp_C", ColumnNeed::kAlways, [](SensorSample& s, double v) { s.temp_C = v; }},
    {"acc_x_g", ColumnNeed::kAccelerometer, [](SensorSample& s, double v) { s.acc_g.x() = v; }},
    {"acc_y_g", ColumnNeed::kAccelerometer, [](SensorSample& s, double v) { s.acc_g.y() = v; }},
    {"acc_z_g", ColumnNeed::kAccelerometer, [](SensorSample& s, double v) { s.acc_g.z() = v; }},
    {"tilt_pitch_deg", ColumnNeed::kTwoAxis, [](SensorSample& s, double v) { s.tilt_pitch_deg = v; }},
    {"tilt_roll_deg", ColumnNeed::kTwoAxis, [](SensorSample& s, double v) { s.tilt_roll_deg = v; }},
    // A gyro cell marks its sample as carrying a gyro: acquisition then checks the rate (a `nan`
    // is flagged gyro_not_finite, like any other channel) and the AHRS runs on it.
    {"gyro_x_dps", ColumnNeed::kGyro, [](SensorSample& s, double v) { s.gyro_present = true; s.gyro_dps.x() = v; }},
    {"gyro_y_dps", ColumnNeed::kGyro, [](SensorSample& s, double v) { s.gyro_present = true; s.gyro_dps.y() = v; }},
    {"gyro_z_dps", ColumnNeed::kGyro, [](SensorSample& s, double v) { s.gyro_present = true; s.gyro_dps.z() = v; }},
};
const std::size_t kSensorsCsvColumnCount = std::size(kSensorsCsvColumns);

namespace {

constexpr std::size_t kNone = static_cast<std::size_t>(-1);
constexpr double kMaxTime_s = 9e9;  // int64 nanoseconds reach 9.22e9 s
constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

// A cell in double quotes (spreadsheets quote text, some quote everything) loses them. A quote
// anywhere else, or inside, cannot be part of a name or a number: the caller reports it.
bool unquote(std::string_view& cell) {
  if (cell.empty() || (cell.front() != '"' && cell.back() != '"')) return cell.find('"') == std::string_view::npos;
  if (cell.size() < 2 || cell.front() != '"' || cell.back() != '"') return false;
  cell = trim(cell.substr(1, cell.size() - 2));
  return cell.find('"') == std::string_view::npos;
}

std::string quoted(std::string_view cell) {
  constexpr std::size_t kShown = 40;
  std::string s = "'";
  for (char c : cell.substr(0, kShown)) s += (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) ? '?' : c;
  if (cell.size() > kShown) s += "...";
  return s + "'";
}

bool needed(ColumnNeed need, TiltSensorKind tilt) {
  switch (need) {
    case ColumnNeed::kAlways: return true;
    case ColumnNeed::kAccelerometer: return tilt == TiltSensorKind::kAccelerometer;
    case ColumnNeed::kTwoAxis: return tilt == TiltSensorKind::kTwoAxis;
    case ColumnNeed::kOptional:
    case ColumnNeed::kGyro: return false;
  }
  return false;
}
bool read_in(ColumnNeed need, TiltSensorKind tilt) {
  return need == ColumnNeed::kOptional || need == ColumnNeed::kGyro || needed(need, tilt);
}

enum class NumberResult { kOk, kNotANumber, kTooLarge };

// from_chars on the buffer itself. Out of range, from_chars leaves the value alone: strtod on a
// bounded copy tells underflow (reads as the nearest double, a zero of the cell's sign) from
// overflow (an error: `inf` is the way to write infinity).
NumberResult parse_number(std::string_view cell, double& out) {
  if (cell.size() > 1 && cell.front() == '+' && cell[1] != '-') cell.remove_prefix(1);
  if (cell.empty()) return NumberResult::kNotANumber;
  const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), out);
  if (end != cell.data() + cell.size()) return NumberResult::kNotANumber;
  if (ec == std::errc()) return NumberResult::kOk;
  if (ec != std::errc::result_out_of_range) return NumberResult::kNotANumber;
  std::array<char, 512> copy{};
  if (cell.size() >= copy.size()) return NumberResult::kTooLarge;
  std::memcpy(copy.data(), cell.data(), cell.size());
  const double v = std::strtod(copy.data(), nullptr);
  if (std::isinf(v)) return NumberResult::kTooLarge;
  out = v;  // +/-0 or the smallest subnormal: what the decimal rounds to
  return NumberResult::kOk;
}

}  // namespace

SensorsCsvReader::SensorsCsvReader(TiltSensorKind tilt_sensor, std::size_t buffer_bytes)
    : tilt_sensor_(tilt_sensor),
      buffer_(std::make_unique_for_overwrite<char[]>(buffer_bytes < 16 ? 16 : buffer_bytes)),
      capacity_(buffer_bytes < 16 ? 16 : buffer_bytes),
      cell_of_column_(kSensorsCsvColumnCount, kNone) {}

SensorsCsvReader::~SensorsCsvReader() {
  if (own_fd_) ::close(fd_);
}

bool SensorsCsvReader::open(const std::string& path) {
  if (path == "-") {
    fd_ = STDIN_FILENO;
  } else {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) {
      error_ = "cannot read '" + path + "': " + std::strerror(errno);
      return false;
    }
    own_fd_ = true;
  }
  struct stat st {};
  if (::fstat(fd_, &st) == 0) {
    if (S_ISDIR(st.st_mode)) {
      error_ = "cannot read '" + path + "': it is a directory";
      return false;
    }
    if (S_ISREG(st.st_mode)) size_bytes_ = static_cast<std::uint64_t>(st.st_size);
  }
  return true;
}

void SensorsCsvReader::open_text(std::string_view text) {
  text_ = text;
  size_bytes_ = text.size();
}

bool SensorsCsvReader::fail(std::string message) {
  error_ = std::move(message);
  return false;
}

bool SensorsCsvReader::fail_at_cell(std::size_t cell, std::string_view what) {
  std::string where = "line " + std::to_string(line_number_) + ", column ";
  if (have_header_ && cell < header_cells_ && column_of_cell_[cell] >= 0) {
    where.append(1, '\'').append(kSensorsCsvColumns[column_of_cell_[cell]].name).append(1, '\'');
  } else {
    where.append(std::to_string(cell + 1));
  }
  return fail(where.append(": ").append(what));
}

// Moves what is left to the front and reads until the buffer is full or the input ends.
bool SensorsCsvReader::fill() {
  if (begin_ > 0) {
    std::memmove(buffer_.get(), buffer_.get() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  while (end_ < capacity_ && !eof_) {
    if (fd_ < 0) {
      const std::size_t n = std::min(capacity_ - end_, text_.size());
      std::memcpy(buffer_.get() + end_, text_.data(), n);
      text_.remove_prefix(n);
      end_ += n;
      if (text_.empty()) eof_ = true;
      continue;
    }
    const ssize_t n = ::read(fd_, buffer_.get() + end_, capacity_ - end_);
    // A signal (the commands' handlers do not restart reads): the caller decides what it means.
    if (n < 0 && errno == EINTR) return fail("line " + std::to_string(line_number_ + 1) + ": interrupted by a signal");
    if (n < 0) return fail("line " + std::to_string(line_number_ + 1) + ": read error: " + std::strerror(errno));
    if (n == 0) eof_ = true;
    end_ += static_cast<std::size_t>(n);
    if (n > 0) return true;  // a pipe delivers what it has: parse it rather than wait for more
  }
  return true;
}

// The next line without its '\n'; false at the end of the input or on an error (error_ set).
bool SensorsCsvReader::next_line(std::string_view& line) {
  for (;;) {
    const char* start = buffer_.get() + begin_;
    const void* newline = std::memchr(start, '\n', end_ - begin_);
    if (newline != nullptr) {
      const std::size_t length = static_cast<const char*>(newline) - start;
      line = std::string_view(start, length);
      begin_ += length + 1;
      bytes_consumed_ += length + 1;
      ++line_number_;
      return true;
    }
    if (eof_) {
      if (begin_ == end_) return false;
      line = std::string_view(start, end_ - begin_);
      bytes_consumed_ += end_ - begin_;
      begin_ = end_;
      ++line_number_;
      return true;
    }
    if (begin_ == 0 && end_ == capacity_) {
      return fail("line " + std::to_string(line_number_ + 1) + ": no end of line within " + std::to_string(capacity_) +
                  " bytes (binary data, or not a sensors.csv)");
    }
    if (!fill()) return false;
  }
}

bool SensorsCsvReader::parse_header(std::string_view line) {
  header_line_ = line_number_;
  if (line_number_ == 1 && line.substr(0, kUtf8Bom.size()) == kUtf8Bom) line.remove_prefix(kUtf8Bom.size());
  column_of_cell_.clear();
  std::size_t cell = 0;
  for (std::size_t start = 0;; ++cell) {
    const std::size_t comma = line.find(',', start);
    std::string_view name = trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (!unquote(name)) return fail_at_cell(cell, "unbalanced quotes in a column name: " + quoted(name));
    int known = -1;
    if (read_flags_ && name == "flags") {
      if (flags_cell_ != kNone) return fail_at_cell(cell, "duplicated column 'flags': which one is meant?");
      flags_cell_ = cell;
    }
    for (std::size_t k = 0; k < kSensorsCsvColumnCount; ++k) {
      if (kSensorsCsvColumns[k].name != name) continue;
      if (cell_of_column_[k] != kNone) {
        return fail_at_cell(cell, "duplicated column '" + std::string(name) + "' (also column " +
                                      std::to_string(cell_of_column_[k] + 1) + "): which one is meant?");
      }
      cell_of_column_[k] = cell;
      if (read_in(kSensorsCsvColumns[k].need, tilt_sensor_)) known = static_cast<int>(k);
    }
    column_of_cell_.push_back(known);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  header_cells_ = cell + 1;
  for (std::size_t k = 0; k < kSensorsCsvColumnCount; ++k) {
    if (needed(kSensorsCsvColumns[k].need, tilt_sensor_) && cell_of_column_[k] == kNone) {
      return fail("line " + std::to_string(line_number_) + ": missing required column '" +
                  std::string(kSensorsCsvColumns[k].name) + "'");
    }
  }
  // Some gyro axes without the others: which are missing, and what the rule is.
  std::string gyro_missing;
  std::size_t gyro_columns = 0, gyro_found = 0;
  for (std::size_t k = 0; k < kSensorsCsvColumnCount; ++k) {
    if (kSensorsCsvColumns[k].need != ColumnNeed::kGyro) continue;
    ++gyro_columns;
    if (cell_of_column_[k] != kNone) {
      ++gyro_found;
    } else {
      gyro_missing.append(gyro_missing.empty() ? "'" : ", '").append(kSensorsCsvColumns[k].name).append(1, '\'');
    }
  }
  if (gyro_found > 0 && gyro_found < gyro_columns) {
    return fail("line " + std::to_string(line_number_) + ": missing gyro column" + (gyro_columns - gyro_found > 1 ? "s " : " ") +
                gyro_missing + ": a rate gyro needs gyro_x_dps, gyro_y_dps and gyro_z_dps (none of them: no gyro)");
  }
  have_header_ = true;
  return true;
}

bool SensorsCsvReader::parse_row(std::string_view line, SensorSample& out) {
  out = SensorSample{};
  FlagWord recorded_flags = 0;
  double time_s = 0.0;
  std::string_view time_cell;
  std::size_t cell = 0;
  const char* p = line.data();
  const char* const end = line.data() + line.size();
  for (;; ++cell) {
    const char* comma = static_cast<const char*>(std::memchr(p, ',', static_cast<std::size_t>(end - p)));
    const char* cell_end = comma != nullptr ? comma : end;
    if (cell >= header_cells_) {
      std::size_t cells = cell + 1;
      for (const char* q = cell_end; q != end; ++q) cells += *q == ',' ? 1 : 0;
      return fail("line " + std::to_string(line_number_) + ": long row: " + std::to_string(cells) +
                  " cells, the header (line " + std::to_string(header_line_) + ") has " + std::to_string(header_cells_));
    }
    const int column = column_of_cell_[cell];
    if (cell == flags_cell_) {
      // A flag word: a whole number of 32 bits, nothing else (a fraction is not a set of bits).
      const std::string_view text = trim(std::string_view(p, static_cast<std::size_t>(cell_end - p)));
      std::uint64_t word = 0;
      const auto [last, ec] = std::from_chars(text.data(), text.data() + text.size(), word);
      if (text.empty() || ec != std::errc() || last != text.data() + text.size() || word > 0xFFFFFFFFu) {
        return fail_at_cell(cell, "not a flag word (a whole number 0..4294967295): " + quoted(text));
      }
      recorded_flags = static_cast<FlagWord>(word);
    }
    if (column >= 0) {
      std::string_view text = trim(std::string_view(p, static_cast<std::size_t>(cell_end - p)));
      if (!text.empty() && (text.front() == '"' || text.back() == '"') && !unquote(text)) {
        return fail_at_cell(cell, "unbalanced quotes: " + quoted(text));
      }
      double value = 0.0;
      switch (parse_number(text, value)) {
        case NumberResult::kOk: break;
        case NumberResult::kNotANumber: return fail_at_cell(cell, "not a number: " + quoted(text));
        case NumberResult::kTooLarge:
          return fail_at_cell(cell, "number beyond the largest double (1.8e308): " + quoted(text) +
                                        " (write inf if infinity is meant)");
      }
      const SensorsCsvColumn& c = kSensorsCsvColumns[column];
      if (c.store != nullptr) {
        c.store(out, value);
      } else {
        time_s = value;
        time_cell = text;
      }
    }
    if (comma == nullptr) break;
    p = comma + 1;
  }
  if (cell + 1 < header_cells_) {
    return fail("line " + std::to_string(line_number_) + ": short row: " + std::to_string(cell + 1) +
                " cells, the header (line " + std::to_string(header_line_) + ") has " + std::to_string(header_cells_));
  }
  // Time stamps become integer nanoseconds: beyond +/-9e9 s they do not fit an int64, and two
  // stamps closer than a nanosecond would become equal.
  if (!std::isfinite(time_s) || std::fabs(time_s) > kMaxTime_s) {
    return fail("line " + std::to_string(line_number_) + ", column 'time_s': time stamp " + quoted(time_cell) +
                " is out of range (|t| <= 9e9 s)");
  }
  out.time_ns = from_seconds(time_s);
  if (rows_ > 0 && out.time_ns <= last_time_ns_) {
    return fail("line " + std::to_string(line_number_) + ", column 'time_s': time stamp " + quoted(time_cell) +
                " does not increase");
  }
  last_time_ns_ = out.time_ns;
  out.flags = recorded_flags;
  ++rows_;
  return true;
}

SensorsCsvReader::Status SensorsCsvReader::next(SensorSample& out) {
  if (!error_.empty()) return Status::kError;
  std::string_view line;
  for (;;) {
    if (!next_line(line)) {
      if (!error_.empty()) return Status::kError;
      if (!have_header_) {
        fail("line " + std::to_string(std::max<std::uint64_t>(line_number_, 1)) + ": empty file, expected a header row");
        return Status::kError;
      }
      if (rows_ == 0) {
        fail("line " + std::to_string(header_line_) + ": a header and no data rows: nothing to replay");
        return Status::kError;
      }
      return Status::kEnd;
    }
    if (std::memchr(line.data(), '\0', line.size()) != nullptr) {
      const std::size_t at = static_cast<std::size_t>(static_cast<const char*>(std::memchr(line.data(), '\0', line.size())) - line.data());
      const std::size_t cell = static_cast<std::size_t>(std::count(line.begin(), line.begin() + static_cast<std::ptrdiff_t>(at), ','));
      fail_at_cell(cell, "a NUL byte: binary data, not text");
      return Status::kError;
    }
    if (trim(line).empty()) continue;  // blank lines (e.g. a trailing newline) carry nothing
    if (!have_header_) {
      if (!parse_header(line)) return Status::kError;
      continue;
    }
    return parse_row(line, out) ? Status::kSample : Status::kError;
  }
}

bool SensorsCsvReader::has_column(std::string_view name) const {
  for (std::size_t k = 0; k < kSensorsCsvColumnCount; ++k) {
    if (kSensorsCsvColumns[k].name == name) return have_header_ && cell_of_column_[k] != kNone;
  }
  return false;
}

SensorsCsv parse_sensors_csv(std::string_view text, TiltSensorKind tilt_sensor, std::size_t buffer_bytes) {
  SensorsCsv result;
  // A buffer longer than the text changes nothing (every line fits either way): no larger.
  SensorsCsvReader reader(tilt_sensor, std::min(buffer_bytes, text.size() + 1));
  reader.open_text(text);
  SensorSample s;
  SensorsCsvReader::Status status;
  while ((status = reader.next(s)) == SensorsCsvReader::Status::kSample) result.samples.push_back(s);
  if (status == SensorsCsvReader::Status::kError) result.error = reader.error();
  return result;
}

SensorsCsv read_sensors_csv(const std::string& path, TiltSensorKind tilt_sensor) {
  SensorsCsv result;
  SensorsCsvReader reader(tilt_sensor);
  if (!reader.open(path)) {
    result.error = reader.error();
    return result;
  }
  SensorSample s;
  SensorsCsvReader::Status status;
  while ((status = reader.next(s)) == SensorsCsvReader::Status::kSample) result.samples.push_back(s);
  if (status == SensorsCsvReader::Status::kError) result.error = path + ": " + reader.error();
  return result;
}

SensorsCsvWriter::SensorsCsvWriter(std::FILE* out, bool with_gyro) : out_(out), with_gyro_(with_gyro) {
  std::fputs(with_gyro_ ? "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,tilt_pitch_deg,tilt_roll_deg,flags,"
                          "gyro_x_dps,gyro_y_dps,gyro_z_dps\n"
                        : "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,tilt_pitch_deg,tilt_roll_deg,flags\n",
             out_);
}

void SensorsCsvWriter::write(const SensorSample& s) {
  TextLine line;
  line.seconds_ns(s.time_ns);
  for (double v : {s.mag_G.x(), s.mag_G.y(), s.mag_G.z(), s.acc_g.x(), s.acc_g.y(), s.acc_g.z(), s.temp_C,
                   s.tilt_pitch_deg, s.tilt_roll_deg}) {
    line.character(',');
    line.shortest(v);
  }
  line.character(',');
  line.integer(s.flags);
  if (with_gyro_) {
    for (double v : {s.gyro_dps.x(), s.gyro_dps.y(), s.gyro_dps.z()}) {
      line.character(',');
      line.shortest(v);
    }
  }
  line.write_line(out_);
}

}  // namespace strapdown
