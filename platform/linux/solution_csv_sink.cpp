#include "platform/linux/solution_csv_sink.hpp"

namespace strapdown {

SolutionCsvSink::SolutionCsvSink(std::FILE* out) : out_(out) {
  std::fputs("time_s,heading_mag_deg,pitch_deg,roll_deg,heading_rate_deg_s,heading_valid,attitude_valid,"
             "flags,field_mG,dip_deg,heading_true_deg,declination_deg,heading_true_valid,heading_mode,heading_free_s\n",
             out_);
}

void SolutionCsvSink::publish(const AttitudeSolution& s, const NodeStatus& /*status*/) {
  std::fprintf(out_, "%.9f,%.9f,%.9f,%.9f,%.6f,%d,%d,%u,%.4f,%.6f,%.9f,%.6f,%d,%s,%.3f\n", to_seconds(s.time_ns),
               s.heading_mag_deg, s.pitch_deg, s.roll_deg, s.heading_rate_deg_s, s.heading_valid ? 1 : 0,
               s.attitude_valid ? 1 : 0, static_cast<unsigned>(s.flags), s.field_strength_G * 1e3, s.dip_deg,
               s.heading_true_deg, s.declination_deg, s.heading_true_valid ? 1 : 0, heading_mode_name(s.heading_mode),
               s.heading_free_s);
}

}  // namespace strapdown
