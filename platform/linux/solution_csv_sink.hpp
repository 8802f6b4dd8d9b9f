// solution.csv: one row per published solution.
//   time_s, heading_mag_deg, pitch_deg, roll_deg, heading_rate_deg_s, heading_valid,
//   attitude_valid, flags (bits: interfaces/flags.hpp, listed in the README), field_mG, dip_deg,
//   heading_true_deg, declination_deg (east +), heading_true_valid
#pragma once

#include <cstdio>

#include "interfaces/solution_sink_port.hpp"
#include "platform/linux/text_line.hpp"

namespace strapdown {

class SolutionCsvSink final : public SolutionSinkPort {
 public:
  explicit SolutionCsvSink(std::FILE* out);
  void publish(const AttitudeSolution& solution, const NodeStatus& status) override;

 private:
  std::FILE* out_;
  TextLine line_;  // one line at a time, in place: publishing allocates nothing
};

}  // namespace strapdown
