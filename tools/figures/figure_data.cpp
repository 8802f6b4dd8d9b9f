// figure_data: the data behind the application note's figures, computed with the node's own
// heading maths and simulator (tools/plots.sh draws them into docs/figures/).
//   figure_data fig4 OUT.csv     heading error from pitch, without and with tilt compensation
//   figure_data fig14 OUT.csv    heading error from tilt-sensor errors (0.2 deg pitch/roll)
//   figure_data budget OUT.csv   the error budget: our Monte Carlo beside the note's figures
#include <cstdio>
#include <cstring>
#include <string>

#include "components/attitude_heading/attitude_heading.hpp"
#include "interfaces/frames.hpp"
#include "platform/sim/error_budget.hpp"

using namespace strapdown;
namespace hm = strapdown::heading_math;

namespace {

double compensated_error(double heading_deg, double pitch_deg, double roll_deg, double dip_deg,
                         double pitch_error_deg, double roll_error_deg) {
  const Eigen::Vector3d field = body_from_ned(deg_to_rad(heading_deg), deg_to_rad(pitch_deg), deg_to_rad(roll_deg)) *
                                field_ned(0.5, dip_deg, 0.0);
  const hm::Tilt tilt{deg_to_rad(pitch_deg + pitch_error_deg), deg_to_rad(roll_deg + roll_error_deg)};
  return wrap_180(hm::heading_deg(hm::horizontal_field(field, tilt)) - heading_deg);
}

int fig4(std::FILE* out) {
  const double dip = 40.0;
  std::fputs("heading_deg", out);
  const double pitches[] = {5.0, 10.0, 20.0, 30.0};
  for (double p : pitches) std::fprintf(out, ",uncompensated_pitch_%g,compensated_pitch_%g", p, p);
  std::fputs("\n", out);
  for (int h = 0; h <= 360; h += 2) {
    std::fprintf(out, "%d", h);
    for (double p : pitches) {
      const Eigen::Vector3d m = body_from_ned(deg_to_rad(h), deg_to_rad(p), 0.0) * field_ned(0.5, dip, 0.0);
      std::fprintf(out, ",%.6f,%.3e", wrap_180(hm::uncompensated_heading_deg(m) - h), compensated_error(h, p, 0, dip, 0, 0));
    }
    std::fputs("\n", out);
  }
  return 0;
}

int fig14(std::FILE* out) {
  struct Case {
    const char* name;
    double pitch_error, roll_error;
  };
  const Case cases[] = {{"0.2P", 0.2, 0.0}, {"0.2R", 0.0, 0.2}, {"0.2P/0.2R", 0.2, 0.2}, {"0.3P", 0.3, 0.0}};
  const double dips[] = {40.0, 60.0};
  std::fputs("heading_deg", out);
  for (double d : dips)
    for (const Case& c : cases) std::fprintf(out, ",dip%g_%s", d, c.name);
  std::fputs("\n", out);
  for (int h = 0; h <= 360; h += 2) {
    std::fprintf(out, "%d", h);
    for (double d : dips)
      for (const Case& c : cases) std::fprintf(out, ",%.6f", compensated_error(h, 0.0, 0.0, d, c.pitch_error, c.roll_error));
    std::fputs("\n", out);
  }
  return 0;
}

int budget(std::FILE* out) {
  std::fputs("dip_deg,contribution,note_deg,rms_deg,p95_deg,max_deg\n", out);
  for (double dip : {40.0, 70.0}) {
    sim::ErrorBudgetOptions o;
    o.dip_deg = dip;
    for (const sim::ErrorBudgetRow& r : sim::run_error_budget(o)) {
      std::fprintf(out, "%g,\"%s\",%.4f,%.4f,%.4f,%.4f\n", dip, r.contribution.c_str(), r.note_deg, r.rms_deg, r.p95_deg, r.max_deg);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: figure_data fig4|fig14|budget OUT.csv\n");
    return 2;
  }
  std::FILE* out = std::fopen(argv[2], "w");
  if (out == nullptr) {
    std::fprintf(stderr, "figure_data: cannot write %s\n", argv[2]);
    return 2;
  }
  const std::string what = argv[1];
  int rc = 2;
  if (what == "fig4") rc = fig4(out);
  else if (what == "fig14") rc = fig14(out);
  else if (what == "budget") rc = budget(out);
  else std::fprintf(stderr, "figure_data: unknown figure '%s'\n", argv[1]);
  std::fclose(out);
  return rc;
}
