#include "libraries/compass_swing/compass_swing.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "interfaces/frames.hpp"

namespace strapdown {

bool CompassSwing::add(const SwingPoint& p) {
  if (count_ >= kMaxPoints || !std::isfinite(p.magnetic_deg) || !std::isfinite(p.indicated_deg)) return false;
  points_[count_++] = {wrap_360(p.magnetic_deg), wrap_360(p.indicated_deg)};
  return true;
}

bool CompassSwing::drop_last() {
  if (count_ == 0) return false;
  --count_;
  return true;
}

SwingFit CompassSwing::fit() const {
  SwingFit f;
  f.points = count_;
  char why[160];
  if (count_ < kMinPoints) {
    std::snprintf(why, sizeof why, "too few headings (%zu < %zu): swing at 8 or 12 headings round the rose", count_, kMinPoints);
    f.reason = why;
    return f;
  }
  // The widest stretch of the rose without a point: the sin/cos terms are not determined across it.
  std::array<double, kMaxPoints> sorted{};
  for (std::size_t i = 0; i < count_; ++i) sorted[i] = points_[i].magnetic_deg;
  std::sort(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(count_));
  double gap = 360.0 - (sorted[count_ - 1] - sorted[0]);
  double gap_from = sorted[count_ - 1];
  for (std::size_t i = 1; i < count_; ++i) {
    if (sorted[i] - sorted[i - 1] > gap) {
      gap = sorted[i] - sorted[i - 1];
      gap_from = sorted[i - 1];
    }
  }
  if (gap > kMaxGap_deg) {
    std::snprintf(why, sizeof why, "no heading between %03.0f and %03.0f (a gap of %.0f deg > %.0f): swing all round the rose",
                  gap_from, wrap_360(gap_from + gap), gap, kMaxGap_deg);
    f.reason = why;
    return f;
  }
  const auto n = static_cast<Eigen::Index>(count_);
  Eigen::MatrixXd design(n, 5);
  Eigen::VectorXd deviation(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const SwingPoint& p = points_[static_cast<std::size_t>(i)];
    const double psi = deg_to_rad(p.indicated_deg);
    design.row(i) << 1.0, std::sin(psi), std::cos(psi), std::sin(2.0 * psi), std::cos(2.0 * psi);
    deviation(i) = wrap_180(p.indicated_deg - p.magnetic_deg);
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(design);
  if (qr.rank() < 5) {
    f.reason = "the headings do not determine the five coefficients (rank-deficient): use distinct headings round the rose";
    return f;
  }
  const Eigen::VectorXd x = qr.solve(deviation);
  f.coefficients = {x(0), x(1), x(2), x(3), x(4)};
  double sum_sq = 0.0, sum_sq_before = 0.0;
  for (std::size_t i = 0; i < count_; ++i) {
    const SwingPoint& p = points_[i];
    const double r = wrap_180(f.coefficients.corrected_deg(p.indicated_deg) - p.magnetic_deg);
    f.residual_deg[i] = r;
    sum_sq += r * r;
    sum_sq_before += deviation(static_cast<Eigen::Index>(i)) * deviation(static_cast<Eigen::Index>(i));
    f.max_residual_deg = std::max(f.max_residual_deg, std::abs(r));
  }
  f.rms_residual_deg = std::sqrt(sum_sq / static_cast<double>(count_));
  f.rms_deviation_before_deg = std::sqrt(sum_sq_before / static_cast<double>(count_));
  if (!f.coefficients.all_finite()) {
    f.reason = "the fit is not finite";
    return f;
  }
  f.ok = true;
  return f;
}

}  // namespace strapdown
