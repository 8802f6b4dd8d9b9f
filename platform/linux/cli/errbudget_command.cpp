// strapdown errbudget: the application note's heading error budget, measured by Monte Carlo
// through our own heading maths, next to the note's figures.
#include <cstdio>
#include <optional>
#include <vector>

#include "platform/linux/cli/commands.hpp"
#include "platform/linux/cli/number_checks.hpp"
#include "platform/sim/error_budget.hpp"

namespace strapdown::cli {
namespace {

struct ErrbudgetArgs {
  std::vector<double> dips_deg = {20.0, 40.0, 60.0, 75.0};
  sim::ErrorBudgetOptions options;
  std::optional<double> horizontal_field_mG;
};

int errbudget(const ErrbudgetArgs& a) {
  sim::ErrorBudgetOptions base = a.options;
  if (a.horizontal_field_mG) base.horizontal_field_G = *a.horizontal_field_mG * 1e-3;
  std::printf("Heading error budget, Monte Carlo (%d random attitudes per row: heading 0-360 deg, "
              "|pitch|,|roll| <= %.0f deg), horizontal field %.0f mG\n",
              base.trials, base.max_tilt_deg, base.horizontal_field_G * 1e3);
  for (double dip : a.dips_deg) {
    sim::ErrorBudgetOptions o = base;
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
  sub->add_option("--dips-deg", args->dips_deg, "inclinations to evaluate (at +/-90 the horizontal field is zero)")
      ->check(finite_in(-90.0, 90.0, Ends::kOpen));
  sub->add_option("--trials", args->options.trials, "random attitudes per row")->check(CLI::Range(100, 10000000));
  sub->add_option("--max-tilt-deg", args->options.max_tilt_deg, "largest |pitch| and |roll| drawn")->check(finite_in(0.0, 80.0));
  sub->add_option("--horizontal-field-mG", args->horizontal_field_mG, "horizontal field")->check(positive_up_to(10000.0));
  sub->add_option("--seed", args->options.seed, "random seed");
  return [args] { return errbudget(*args); };
}

}  // namespace strapdown::cli
