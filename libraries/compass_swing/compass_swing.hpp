// compass_swing: the installer's compass swing on a compass rose (the note's refs. 10-11). At
// each known magnetic heading the node's averaged indicated heading is one point; five classical
// coefficients are fitted to the deviations by least squares:
//   delta(psi) = A + B sin(psi) + C cos(psi) + D sin(2 psi) + E cos(2 psi)
// with delta = indicated - magnetic and psi the indicated heading (the node corrects what it
// indicates: interfaces/calibration.hpp). Not real-time: run by the command line or a worker.
#pragma once

#include <array>
#include <cstddef>
#include <string>

#include "interfaces/calibration.hpp"

namespace strapdown {

struct SwingPoint {
  double magnetic_deg = 0.0;   // the known heading of the rose line the aircraft stands on
  double indicated_deg = 0.0;  // the node's averaged heading there, without any swing correction
};

struct SwingFit {
  bool ok = false;
  std::string reason;                       // why not, when !ok
  DeviationCoefficients coefficients{};
  std::size_t points = 0;
  // After correction, at the swing's points (indicated corrected - magnetic), degrees.
  std::array<double, 36> residual_deg{};
  double rms_residual_deg = 0.0;
  double max_residual_deg = 0.0;            // largest |residual|
  double rms_deviation_before_deg = 0.0;    // of the raw deviations, for comparison
};

class CompassSwing {
 public:
  static constexpr std::size_t kMaxPoints = 36;
  static constexpr std::size_t kMinPoints = 6;      // five unknowns and one to judge the fit
  static constexpr double kMaxGap_deg = 95.0;       // 8 points with one skipped still fit

  // The headings an installer is asked for: 8 (every 45 deg) or 12 (every 30 deg) from north.
  static double proposed_heading_deg(std::size_t index, std::size_t count) {
    return 360.0 * static_cast<double>(index) / static_cast<double>(count);
  }

  void clear() { count_ = 0; }
  // false when full or not finite.
  bool add(const SwingPoint& p);
  // Replaces the last point (a "redo"): false when there is none.
  bool drop_last();
  std::size_t size() const { return count_; }
  const SwingPoint& point(std::size_t i) const { return points_[i]; }

  // Least squares (Eigen, QR) of the five coefficients; refuses too few points, a gap between
  // neighbouring headings wider than kMaxGap_deg, and a rank-deficient design.
  SwingFit fit() const;

 private:
  std::array<SwingPoint, kMaxPoints> points_{};
  std::size_t count_ = 0;
};

}  // namespace strapdown
