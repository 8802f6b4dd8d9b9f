// strapdown errbudget: the application note's heading error budget, measured by Monte Carlo
// through our own heading maths, next to the note's figures.
#include <cstdio>
#include <vector>

#include "platform/linux/cli/commands.hpp"
#include "platform/sim/error_budget.hpp"

namespace strapdown::cli {
namespace {

struct ErrbudgetArgs {
  std::vector<double> dips_deg = {20.0, 40.0, 60.0, 75.0};
  sim::ErrorBudgetOptions options;
};

int errbudget(const ErrbudgetArgs& a) {
  std::printf("Heading error budget, Monte Carlo (%d random attitudes per row: heading 0-360 deg, "
              "|pitch|,|roll| <= %.0f deg), horizontal field %.0f mG\n",
              a.options.trials, a.options.max_tilt_deg, a.options.horizontal_field_G * 1e3);
  for (double dip : a.dips_deg) {
    sim::ErrorBudgetOptions o = a.options;
    o.dip_deg = dip;
    std::printf("\ndip %.0f deg (|F| = %.0f mG)\n", dip, o.horizontal_field_G / std::cos(dip * 3.14159265358979 / 180) * 1e3);
    std::printf("  %-44s %8s %8s %8s %8s\n", "contribution", "note", "rms", "p95", "max");
    for (const sim::ErrorBudgetRow& r : sim::run_error_budget(o)) {
      char note[16];
      if (r.note_deg < 0) {
        std::snprintf(note, sizeof note, "%8s", "-");
      } else {
        std::snprintf(note, sizeof note, "%8.2f", r.note_deg);
      }
      std::printf("  %-44s %s %8.3f %8.3f %8.3f\n", r.contribution.c_str(), note, r.rms_deg, r.p95_deg, r.max_deg);
    }
  }
  std::printf("\nAll figures in degrees of heading. The note's figures are for a 200 mG horizontal field; "
              "its tilt row is 0.3 deg of pitch error alone (Figure 14).\n");
  return kExitOk;
}

}  // namespace

Command add_errbudget(CLI::App& app) {
  auto args = std::make_shared<ErrbudgetArgs>();
  CLI::App* sub = app.add_subcommand("errbudget", "Monte-Carlo heading error budget next to the note's Table 1");
  sub->add_option("--dips-deg", args->dips_deg, "inclinations to evaluate");
  sub->add_option("--trials", args->options.trials, "random attitudes per row")->check(CLI::Range(100, 10000000));
  sub->add_option("--max-tilt-deg", args->options.max_tilt_deg, "largest |pitch| and |roll| drawn")->check(CLI::Range(0.0, 80.0));
  sub->add_option("--horizontal-field-mG", [args](const CLI::results_t& r) {
    args->options.horizontal_field_G = std::stod(r[0]) * 1e-3;
    return true;
  }, "horizontal field");
  sub->add_option("--seed", args->options.seed, "random seed");
  return [args] { return errbudget(*args); };
}

}  // namespace strapdown::cli
