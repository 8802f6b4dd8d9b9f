// figure_data: the data behind the application note's figures, computed with the node's own
// heading maths and simulator (tools/plots.sh draws them into docs/figures/).
//   figure_data fig4 OUT.csv     heading error from pitch, without and with tilt compensation
//   figure_data fig14 OUT.csv    heading error from tilt-sensor errors (0.2 deg pitch/roll)
//   figure_data budget OUT.csv   the error budget: our Monte Carlo beside the note's figures
//   figure_data iron OUT.csv     Figures 9-13: the level-swing circle, hard and soft iron, before
//                                and after an ellipsoid calibration from a tumble
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "components/attitude_heading/attitude_heading.hpp"
#include "libraries/calibrator/calibrator.hpp"
#include "platform/sim/sim_clock.hpp"
#include "platform/sim/sim_sensor_port.hpp"
#include "interfaces/frames.hpp"
#include "libraries/heading_math/heading_math.hpp"
#include "platform/sim/error_budget.hpp"
#include "topology/sensor_chain/sensor_chain.hpp"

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

// The simulated sensor head through the node's set/reset sequencer and acquisition.
std::vector<std::pair<SensorSample, double>> fly(const NodeConfig& config, sim::ProfileKind kind, double duration_s) {
  sim::ProfileOptions p;
  p.kind = kind;
  p.swing_rate_deg_s = 360.0 / duration_s;
  const sim::Trajectory trajectory(p);
  SimClock clock;
  sim::SimSensorPort sensor(config, trajectory, clock);
  SensorChain chain(config, sensor, clock);
  std::vector<std::pair<SensorSample, double>> out;
  for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(duration_s * config.frame.rate_Hz); ++i) {
    clock.set_ns(static_cast<TimeNs>(i) * 10 * kNsPerMs);
    const FrameContext f{i, clock.now_ns(), 0.01};
    SensorSample s;
    if (chain.step(f, s)) out.emplace_back(s, trajectory.at(to_seconds(s.time_ns)).heading_deg);
  }
  return out;
}

int iron(std::FILE* out) {
  struct Case {
    const char* name;
    Eigen::Vector3d hard_G;
    Eigen::Matrix3d soft;
  };
  Eigen::Matrix3d soft;
  soft << 1.15, 0.06, 0.0, 0.06, 0.88, 0.0, 0.0, 0.0, 1.0;  // an ellipse with its axes off the body axes
  const Case cases[] = {{"clean", Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity()},
                        {"hard", Eigen::Vector3d(0.08, -0.05, 0.03), Eigen::Matrix3d::Identity()},
                        {"soft", Eigen::Vector3d::Zero(), soft}};
  std::vector<std::vector<double>> columns;
  std::string header = "heading_deg";
  std::vector<double> headings;
  for (const Case& c : cases) {
    NodeConfig config;
    config.sim.dip_deg = 60.0;
    config.sim.field_total_G = 0.4;  // H = 200 mG, the note's horizontal field
    config.sim.hard_iron_G = {c.hard_G.x(), c.hard_G.y(), c.hard_G.z()};
    config.sim.soft_iron = {c.soft(0, 0), c.soft(0, 1), c.soft(0, 2), c.soft(1, 0), c.soft(1, 1),
                            c.soft(1, 2), c.soft(2, 0), c.soft(2, 1), c.soft(2, 2)};
    // Calibrate from a tumble with the node's own calibrator, then swing level.
    const auto tumble = fly(config, sim::ProfileKind::kTumble, 120.0);
    CalibratorOptions options;
    options.expected_field_G = 0.4;
    auto calibrator = std::make_unique<Calibrator>(options);
    for (const auto& [sample, truth] : tumble) calibrator->add(sample);
    const FitResult fit = calibrator->fit(CalibrationRecord{});
    if (!fit.accepted) {
      std::fprintf(stderr, "figure_data: %s calibration rejected: %s\n", c.name, fit.reason.c_str());
      return 1;
    }
    const auto swing = fly(config, sim::ProfileKind::kSwing, 36.0);
    std::vector<double> raw_x, raw_y, raw_err, cal_x, cal_y, cal_err;
    headings.clear();
    for (std::size_t i = 0; i < swing.size(); i += 10) {
      const auto& [sample, truth] = swing[i];
      const hm::Tilt tilt = hm::tilt_from_specific_force(sample.acc_g);
      const Eigen::Vector2d raw = hm::horizontal_field(sample.mag_G, tilt);
      const Eigen::Vector3d corrected = fit.record.table.apply_mag(sample.mag_G);
      const Eigen::Vector2d cal = hm::horizontal_field(corrected, tilt);
      headings.push_back(truth);
      // The note plots Yh positive to the east: our FRD y is right, so -Yh.
      raw_x.push_back(raw.x() * 1e3);
      raw_y.push_back(-raw.y() * 1e3);
      raw_err.push_back(wrap_180(hm::heading_deg(raw) - truth));
      cal_x.push_back(cal.x() * 1e3);
      cal_y.push_back(-cal.y() * 1e3);
      cal_err.push_back(wrap_180(hm::heading_deg(cal) - truth));
    }
    for (const char* what : {"raw_xh_mG", "raw_yh_mG", "raw_error_deg", "cal_xh_mG", "cal_yh_mG", "cal_error_deg"}) {
      header += std::string(",") + c.name + "_" + what;
    }
    for (auto* v : {&raw_x, &raw_y, &raw_err, &cal_x, &cal_y, &cal_err}) columns.push_back(*v);
  }
  std::fprintf(out, "%s\n", header.c_str());
  for (std::size_t row = 0; row < headings.size(); ++row) {
    std::fprintf(out, "%.3f", headings[row]);
    for (const auto& column : columns) std::fprintf(out, ",%.6f", row < column.size() ? column[row] : NAN);
    std::fprintf(out, "\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: figure_data fig4|fig14|budget|iron OUT.csv\n");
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
  else if (what == "iron") rc = iron(out);
  else std::fprintf(stderr, "figure_data: unknown figure '%s'\n", argv[1]);
  std::fclose(out);
  return rc;
}
