#include "platform/sim/error_budget.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "libraries/heading_math/heading_math.hpp"
#include "interfaces/frames.hpp"

namespace strapdown::sim {
namespace {

constexpr double kFullScale_G = 0.4;       // Table 1: FS = 400 mG
constexpr double kNoise_G = 85e-6;
constexpr double kLinearity_G = 0.0005 * kFullScale_G;
constexpr double kHysteresis_G = 0.0008 * kFullScale_G;
constexpr double kRepeatability_G = 0.0008 * kFullScale_G;
constexpr double kAdcLsb_G = 1.6 / 4096.0;  // 12 bits over +/-800 mG
constexpr double kTempResidual_per_C = 1e-4;  // 0.01 %/degC after set/reset
constexpr double kTempSpan_C = 50.0;

struct Trial {
  Eigen::Vector3d field_body_G;
  heading_math::Tilt tilt;      // true tilt
  double heading_deg;
};

using Perturb = std::function<void(Trial&, std::mt19937_64&)>;

// The simulator's model: at most 0.05 %FS off the line, shaped differently on each axis.
double linearity_error(double field_G, double axis_sign) {
  const double u = std::clamp(field_G / kFullScale_G, -1.0, 1.0);
  return axis_sign * kLinearity_G * std::sin(std::numbers::pi * u);
}

double quantize_set_reset(double field_G, double offset_G) {
  // Both conversions are quantised; the set/reset difference halves and averages them.
  const double set = std::round((field_G + offset_G) / kAdcLsb_G);
  const double reset = std::round((-field_G + offset_G) / kAdcLsb_G);
  return 0.5 * (set - reset) * kAdcLsb_G;
}

ErrorBudgetRow evaluate(const std::string& name, double note_deg, const ErrorBudgetOptions& o,
                        const std::vector<Perturb>& perturbations) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> heading(0.0, 360.0);
  std::uniform_real_distribution<double> tilt(-o.max_tilt_deg, o.max_tilt_deg);
  const double total_G = o.horizontal_field_G / std::cos(deg_to_rad(o.dip_deg));
  const Eigen::Vector3d field_ned_G = field_ned(total_G, o.dip_deg, 0.0);
  std::vector<double> errors;
  errors.reserve(static_cast<std::size_t>(o.trials));
  double sum_sq = 0.0;
  for (int i = 0; i < o.trials; ++i) {
    Trial t;
    t.heading_deg = heading(rng);
    t.tilt = {deg_to_rad(tilt(rng)), deg_to_rad(tilt(rng))};
    const double true_heading = t.heading_deg;
    t.field_body_G = body_from_ned(deg_to_rad(t.heading_deg), t.tilt.pitch_rad, t.tilt.roll_rad) * field_ned_G;
    for (const Perturb& p : perturbations) p(t, rng);
    const double estimate = heading_math::heading_deg(heading_math::horizontal_field(t.field_body_G, t.tilt));
    const double error = std::abs(wrap_180(estimate - true_heading));
    errors.push_back(error);
    sum_sq += error * error;
  }
  std::sort(errors.begin(), errors.end());
  return {name, note_deg, std::sqrt(sum_sq / o.trials), errors[static_cast<std::size_t>(0.95 * (errors.size() - 1))],
          errors.back()};
}

}  // namespace

std::vector<ErrorBudgetRow> run_error_budget(const ErrorBudgetOptions& o) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Perturb noise = [normal](Trial& t, std::mt19937_64& rng) mutable {
    for (int a = 0; a < 3; ++a) t.field_body_G[a] += kNoise_G * normal(rng);
  };
  const Perturb linearity = [](Trial& t, std::mt19937_64&) {
    constexpr double kAxisSign[3] = {1.0, -1.0, 1.0};
    for (int a = 0; a < 3; ++a) t.field_body_G[a] += linearity_error(t.field_body_G[a], kAxisSign[a]);
  };
  const Perturb hysteresis = [](Trial& t, std::mt19937_64& rng) {
    std::bernoulli_distribution rising(0.5);
    for (int a = 0; a < 3; ++a) t.field_body_G[a] += rising(rng) ? kHysteresis_G : -kHysteresis_G;
  };
  const Perturb repeatability = [normal](Trial& t, std::mt19937_64& rng) mutable {
    for (int a = 0; a < 3; ++a) t.field_body_G[a] += kRepeatability_G * normal(rng);
  };
  const Perturb adc = [](Trial& t, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> offset(-0.1, 0.1);  // the residual bridge offset, G
    for (int a = 0; a < 3; ++a) t.field_body_G[a] = quantize_set_reset(t.field_body_G[a], offset(rng));
  };
  const Perturb temperature = [](Trial& t, std::mt19937_64& rng) {
    // After set/reset only the axes' sensitivity mismatch remains: 0.01 %/degC over 50 degC.
    std::uniform_real_distribution<double> residual(-kTempResidual_per_C * kTempSpan_C, kTempResidual_per_C * kTempSpan_C);
    for (int a = 0; a < 3; ++a) t.field_body_G[a] *= 1.0 + residual(rng);
  };
  auto tilt_error = [](double error_deg) {
    return Perturb([error_deg](Trial& t, std::mt19937_64& rng) {
      std::bernoulli_distribution positive(0.5);
      t.tilt.pitch_rad += deg_to_rad(positive(rng) ? error_deg : -error_deg);
      t.tilt.roll_rad += deg_to_rad(positive(rng) ? error_deg : -error_deg);
    });
  };
  const Perturb tilt_small = tilt_error(o.tilt_error_small_deg);
  const Perturb tilt_large = tilt_error(o.tilt_error_large_deg);
  char small_label[64], large_label[64];
  std::snprintf(small_label, sizeof small_label, "tilt sensor %.1f deg pitch+roll", o.tilt_error_small_deg);
  std::snprintf(large_label, sizeof large_label, "tilt sensor %.1f deg pitch+roll", o.tilt_error_large_deg);

  std::vector<ErrorBudgetRow> rows;
  rows.push_back(evaluate("noise (85 uG)", 0.01, o, {noise}));
  rows.push_back(evaluate("linearity (0.05 %FS)", 0.06, o, {linearity}));
  rows.push_back(evaluate("hysteresis (0.08 %FS)", 0.09, o, {hysteresis}));
  rows.push_back(evaluate("repeatability (0.08 %FS)", 0.09, o, {repeatability}));
  rows.push_back(evaluate("magnetic sensor total", 0.14, o, {noise, linearity, hysteresis, repeatability}));
  rows.push_back(evaluate("A/D 12 bit, +/-800 mG, set/reset", 0.05, o, {adc}));
  rows.push_back(evaluate("temperature (0.01 %/degC, 50 degC)", 0.29, o, {temperature}));
  rows.push_back(evaluate(small_label, -1.0, o, {tilt_small}));
  rows.push_back(evaluate(large_label, 0.50, o, {tilt_large}));
  rows.push_back(evaluate("total, tilt " + std::string(small_label + 12), -1.0, o,
                          {noise, linearity, hysteresis, repeatability, adc, temperature, tilt_small}));
  rows.push_back(evaluate("total, tilt " + std::string(large_label + 12), 0.98, o,
                          {noise, linearity, hysteresis, repeatability, adc, temperature, tilt_large}));
  return rows;
}

}  // namespace strapdown::sim
