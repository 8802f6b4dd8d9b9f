// Monte-Carlo heading error budget: each error source of the application note's budget (Table 1
// sensor terms, the 12-bit ADC, temperature, the tilt sensor) applied alone, then together, to
// random attitudes, through the node's own heading maths.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace strapdown::sim {

struct ErrorBudgetOptions {
  double horizontal_field_G = 0.2;   // the note's 200 mG
  double dip_deg = 40.0;
  double max_tilt_deg = 30.0;        // attitudes drawn with |pitch|, |roll| up to this
  int trials = 20000;
  std::uint32_t seed = 1;
  double tilt_error_small_deg = 0.1;
  double tilt_error_large_deg = 0.3;
};

struct ErrorBudgetRow {
  std::string contribution;
  double note_deg;        // the note's figure (negative: the note gives none)
  double rms_deg;
  double p95_deg;         // 95th percentile of |error|
  double max_deg;
};

std::vector<ErrorBudgetRow> run_error_budget(const ErrorBudgetOptions& options);

}  // namespace strapdown::sim
