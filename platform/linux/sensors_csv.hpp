// sensors.csv: the recorded-sensor contract.
//   Comma-separated; a header row of named columns in any order; extra columns ignored.
//   Required: time_s, mag_x_G, mag_y_G, mag_z_G, acc_x_g, acc_y_g, acc_z_g, temp_C
//   (with a 2-axis tilt sensor: tilt_pitch_deg, tilt_roll_deg instead of acc_*).
//   Body FRD; field in gauss after set/reset; specific force in g (level at rest: 0, 0, -1).
//   Cells are decimal numbers; `nan` and `inf` are read as such and flagged by acquisition.
// A missing column, a non-numeric cell, a short row, or a time stamp that does not increase (in
// whole nanoseconds) or lies beyond +/-9e9 s (the int64 nanosecond range) is
// an error naming the line and the column.
#pragma once

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "libraries/node_config/node_config.hpp"
#include "interfaces/messages.hpp"
#include "interfaces/physical_sample_port.hpp"

namespace strapdown {

struct SensorsCsv {
  std::vector<SensorSample> samples;
  std::string error;  // empty when the file was read completely
};

SensorsCsv parse_sensors_csv(const std::string& text, TiltSensorKind tilt_sensor);
SensorsCsv read_sensors_csv(const std::string& path, TiltSensorKind tilt_sensor);

// Writes samples in the contract's column order.
class SensorsCsvWriter {
 public:
  explicit SensorsCsvWriter(std::FILE* out);
  void write(const SensorSample& sample);

 private:
  std::FILE* out_;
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

}  // namespace strapdown
