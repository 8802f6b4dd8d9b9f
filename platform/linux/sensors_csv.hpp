// sensors.csv: the recorded-sensor contract.
//   Comma-separated; a header row of named columns in any order; extra columns ignored (`flags`
//   too, unless read_recorded_flags asks for it).
//   Required: time_s, mag_x_G, mag_y_G, mag_z_G, acc_x_g, acc_y_g, acc_z_g, temp_C
//   (with a 2-axis tilt sensor: tilt_pitch_deg, tilt_roll_deg instead of acc_*).
//   Optional: gyro_x_dps, gyro_y_dps, gyro_z_dps, a rate gyro (body FRD, right-handed, deg/s), all
//   three or none: with them every sample carries a gyro (replay runs the AHRS), without them none.
//   Body FRD; field in gauss after set/reset; specific force in g (level at rest: 0, 0, -1).
//   Cells are decimal numbers; `nan` and `inf` are read as such and flagged by acquisition.
//   What spreadsheets write is accepted: a UTF-8 byte-order mark, cells in double quotes, CRLF.
//   A number too small for a double (|x| < 4.9e-324, e.g. 1e-400) reads as zero of its sign
//   (what strtod returns: the nearest double); subnormals are kept as they are. A number too large
//   for a double (1e400) is an error: write `inf` if infinity is meant.
// Errors, each naming the line (and the column where there is one): an empty file, a header
// without data rows, a missing or duplicated column, some but not all gyro columns, a NUL byte, a line longer than the reader's
// buffer, a non-numeric or out-of-range cell, a row shorter or longer than the header, a time stamp
// that does not increase (in whole nanoseconds) or lies beyond +/-9e9 s (the int64 ns range).
//
// The reader streams: it holds one fixed buffer (allocated when it is made) and the current row,
// whatever the length of the file; "-" is standard input.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "libraries/node_config/node_config.hpp"
#include "interfaces/messages.hpp"
#include "interfaces/physical_sample_port.hpp"

namespace strapdown {

// The columns the reader knows: one line each. `need` says when a column must be present;
// kOptional columns are read when present and otherwise leave the sample's default. kGyro columns
// are optional as a set: half a gyro is a broken recording, not a compass-only one.
enum class ColumnNeed { kAlways, kAccelerometer, kTwoAxis, kOptional, kGyro };
struct SensorsCsvColumn {
  std::string_view name;
  ColumnNeed need;
  void (*store)(SensorSample& sample, double value);
};
extern const SensorsCsvColumn kSensorsCsvColumns[];
extern const std::size_t kSensorsCsvColumnCount;

class SensorsCsvReader {
 public:
  static constexpr std::size_t kDefaultBufferBytes = 256 * 1024;  // also the longest line accepted
  enum class Status { kSample, kEnd, kError };

  explicit SensorsCsvReader(TiltSensorKind tilt_sensor, std::size_t buffer_bytes = kDefaultBufferBytes);
  ~SensorsCsvReader();
  SensorsCsvReader(const SensorsCsvReader&) = delete;
  SensorsCsvReader& operator=(const SensorsCsvReader&) = delete;

  // A file ("-": standard input). False (and error()) when it cannot be opened.
  bool open(const std::string& path);
  // Text in memory (tests, fuzzing): the same parser, fed from `text` instead of a file.
  void open_text(std::string_view text);

  // The next data row. kEnd after the last row; kError with error() set (the reader then stays
  // in error). A file that ends after its header is an error, not an empty recording.
  Status next(SensorSample& out);

  // "line N[, column 'NAME']: what" (no path: the caller knows it).
  const std::string& error() const { return error_; }
  std::uint64_t rows() const { return rows_; }
  std::uint64_t line() const { return line_number_; }  // the last line read
  // After the header: whether it has this known column (an optional one absent leaves the
  // samples' default, e.g. no gyro fitted).
  bool has_column(std::string_view name) const;
  // Opt-in (before the header is read): a `flags` column, as `strapdown simulate` writes it (what
  // acquisition flagged when the file was recorded), is read into each sample's flags. Off by
  // default: replay re-validates the samples itself. `calibrate` needs it to leave samples that
  // were saturated at the ADC out of the fit -- the values in the file cannot show it.
  void read_recorded_flags(bool on) { read_flags_ = on; }
  bool has_recorded_flags() const { return have_header_ && flags_cell_ != static_cast<std::size_t>(-1); }
  std::uint64_t bytes_consumed() const { return bytes_consumed_; }
  // The file's size when it is a regular file (for progress), otherwise nullopt.
  std::optional<std::uint64_t> size_bytes() const { return size_bytes_; }
  int fd() const { return fd_; }  // -1 for text in memory

 private:
  bool next_line(std::string_view& line);
  bool fill();
  bool parse_header(std::string_view line);
  bool parse_row(std::string_view line, SensorSample& out);
  bool fail(std::string message);
  bool fail_at_cell(std::size_t cell, std::string_view what);

  TiltSensorKind tilt_sensor_;
  std::unique_ptr<char[]> buffer_;
  std::size_t capacity_;
  std::size_t begin_ = 0;  // unconsumed bytes are buffer_[begin_, end_)
  std::size_t end_ = 0;
  bool eof_ = false;
  int fd_ = -1;
  bool own_fd_ = false;
  std::string_view text_;  // open_text: what is left to feed
  std::optional<std::uint64_t> size_bytes_;
  std::uint64_t bytes_consumed_ = 0;

  std::uint64_t line_number_ = 0;
  std::uint64_t header_line_ = 0;
  bool have_header_ = false;
  std::size_t header_cells_ = 0;
  std::vector<int> column_of_cell_;  // per header cell: index into kSensorsCsvColumns, or -1
  std::vector<std::size_t> cell_of_column_;  // per known column: its cell, or npos
  bool read_flags_ = false;
  std::size_t flags_cell_ = static_cast<std::size_t>(-1);  // the `flags` cell, or npos
  std::uint64_t rows_ = 0;
  TimeNs last_time_ns_ = 0;
  std::string error_;
};

// The whole file in memory (tests, fuzzing): the samples up to the first error.
struct SensorsCsv {
  std::vector<SensorSample> samples;
  std::string error;  // empty when the file was read completely
};
SensorsCsv parse_sensors_csv(std::string_view text, TiltSensorKind tilt_sensor,
                             std::size_t buffer_bytes = SensorsCsvReader::kDefaultBufferBytes);
SensorsCsv read_sensors_csv(const std::string& path, TiltSensorKind tilt_sensor);

// Writes samples in the contract's column order: time as exact nanoseconds, every value as the
// shortest decimal that reads back as the very same double (replay must be bit-exact).
// with_gyro: the three gyro columns follow the others (after flags, so that every column of a
// file without a gyro keeps its place); without, the file is what it was before gyros existed.
class SensorsCsvWriter {
 public:
  explicit SensorsCsvWriter(std::FILE* out, bool with_gyro = false);
  void write(const SensorSample& sample);

 private:
  std::FILE* out_;
  bool with_gyro_;
};

// Plays loaded samples back, one per frame, in order.
class RecordedSamplePort final : public PhysicalSamplePort {
 public:
  explicit RecordedSamplePort(const std::vector<SensorSample>& samples) : samples_(samples) {}
  bool read(SensorSample& out) override {
    if (next_ >= samples_.size()) return false;
    out = samples_[next_++];
    return true;
  }
  std::size_t position() const { return next_; }

 private:
  const std::vector<SensorSample>& samples_;
  std::size_t next_ = 0;
};

// Hands the frame the one sample streamed in for it (replay: read a row, run its frame).
class StreamedSamplePort final : public PhysicalSamplePort {
 public:
  void offer(const SensorSample& sample) {
    sample_ = sample;
    have_ = true;
  }
  bool read(SensorSample& out) override {
    if (!have_) return false;
    out = sample_;
    have_ = false;
    return true;
  }

 private:
  SensorSample sample_;
  bool have_ = false;
};

}  // namespace strapdown
