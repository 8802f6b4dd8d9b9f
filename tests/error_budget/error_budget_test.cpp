#include "platform/sim/error_budget.hpp"

#include <gtest/gtest.h>

#include <map>

using namespace strapdown::sim;

namespace {
std::map<std::string, ErrorBudgetRow> budget(double dip_deg, double max_tilt_deg) {
  ErrorBudgetOptions o;
  o.dip_deg = dip_deg;
  o.max_tilt_deg = max_tilt_deg;
  o.trials = 20000;
  std::map<std::string, ErrorBudgetRow> rows;
  for (const ErrorBudgetRow& r : run_error_budget(o)) rows[r.contribution] = r;
  return rows;
}
}  // namespace

// At 200 mG horizontal, a field error e gives at most e / 200 mG radians of heading: the note's
// Table 1 column. Our Monte Carlo must land on the same figures (max over attitudes).
TEST(ErrorBudget, SensorTermsReproduceTheNotesTable1AtLevel) {
  auto rows = budget(40.0, 0.0);
  EXPECT_NEAR(rows["linearity (0.05 %FS)"].max_deg, 0.06, 0.03);
  EXPECT_NEAR(rows["hysteresis (0.08 %FS)"].max_deg, 0.13, 0.03);   // 0.32 mG on both axes at 45 deg
  EXPECT_NEAR(rows["repeatability (0.08 %FS)"].rms_deg, 0.09, 0.03);
  EXPECT_LT(rows["noise (85 uG)"].rms_deg, 0.03);
  EXPECT_LT(rows["magnetic sensor total"].rms_deg, 0.2);
  EXPECT_GT(rows["magnetic sensor total"].rms_deg, 0.08);
}

TEST(ErrorBudget, TwelveBitAdcWithSetResetStaysNearTheNotesSignalConditioningFigure) {
  auto rows = budget(40.0, 0.0);
  EXPECT_LT(rows["A/D 12 bit, +/-800 mG, set/reset"].rms_deg, 0.08);
  EXPECT_GT(rows["A/D 12 bit, +/-800 mG, set/reset"].rms_deg, 0.01);
}

TEST(ErrorBudget, TemperatureResidualIsBoundedByTheNotes029Degrees) {
  auto rows = budget(40.0, 0.0);
  EXPECT_LT(rows["temperature (0.01 %/degC, 50 degC)"].max_deg, 0.29 + 0.01);
  EXPECT_GT(rows["temperature (0.01 %/degC, 50 degC)"].max_deg, 0.1);
}

TEST(ErrorBudget, TiltErrorsGrowWithDipAsTheNoteWarns) {
  const auto low = budget(20.0, 30.0);
  const auto high = budget(75.0, 30.0);
  const std::string tilt = "tilt sensor 0.3 deg pitch+roll";
  EXPECT_GT(high.at(tilt).rms_deg, 3.0 * low.at(tilt).rms_deg);
  // Figure 14 at dip 40: 0.3 deg pitch error alone gives about 0.5 deg of heading error.
  const auto mid = budget(40.0, 0.0);
  EXPECT_GT(mid.at(tilt).max_deg, 0.3);
  EXPECT_LT(mid.at(tilt).max_deg, 0.8);
}

TEST(ErrorBudget, TotalIsNotSmallerThanItsLargestTerm) {
  auto rows = budget(40.0, 30.0);
  EXPECT_GE(rows["total, tilt 0.3 deg pitch+roll"].rms_deg, rows["tilt sensor 0.3 deg pitch+roll"].rms_deg * 0.95);
}
