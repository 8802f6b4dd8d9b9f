#include "platform/linux/solution_csv_sink.hpp"

#include "platform/linux/text_line.hpp"

namespace strapdown {

SolutionCsvSink::SolutionCsvSink(std::FILE* out) : out_(out) {
  std::fputs("time_s,heading_mag_deg,pitch_deg,roll_deg,heading_rate_deg_s,heading_valid,attitude_valid,"
             "flags,field_mG,dip_deg,heading_true_deg,declination_deg,heading_true_valid,heading_mode,heading_free_s\n",
             out_);
}

// The digits of printf("%.9f,%.9f,%.9f,%.9f,%.6f,%d,%d,%u,%.4f,%.6f,%.9f,%.6f,%d,%s,%.3f"), the format
// this file has always had (the test holds the two equal), at about a tenth of its cost: 1e-9 deg
// is far below any angle's accuracy but keeps replays comparable digit for digit.
void SolutionCsvSink::publish(const AttitudeSolution& s, const NodeStatus& /*status*/) {
  TextLine& l = line_;
  l.seconds_ns(s.time_ns);
  l.character(',');
  l.fixed(s.heading_mag_deg, 9);
  l.character(',');
  l.fixed(s.pitch_deg, 9);
  l.character(',');
  l.fixed(s.roll_deg, 9);
  l.character(',');
  l.fixed(s.heading_rate_deg_s, 6);
  l.character(',');
  l.boolean(s.heading_valid);
  l.character(',');
  l.boolean(s.attitude_valid);
  l.character(',');
  l.integer(s.flags);
  l.character(',');
  l.fixed(s.field_strength_G * 1e3, 4);
  l.character(',');
  l.fixed(s.dip_deg, 6);
  l.character(',');
  l.fixed(s.heading_true_deg, 9);
  l.character(',');
  l.fixed(s.declination_deg, 6);
  l.character(',');
  l.boolean(s.heading_true_valid);
  l.character(',');
  l.text(heading_mode_name(s.heading_mode));
  l.character(',');
  l.fixed(s.heading_free_s, 3);
  l.write_line(out_);
}

}  // namespace strapdown
