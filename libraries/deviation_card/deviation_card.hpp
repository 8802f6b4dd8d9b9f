// deviation_card: what an installer puts beside the compass after a swing -- FOR (the magnetic
// heading wanted) / STEER (what the compass, corrected by the node, shows then) at every 30 deg,
// with the residual deviation after correction -- as text, PNG and PDF (cairo).
#pragma once

#include <array>
#include <string>

#include "libraries/compass_swing/compass_swing.hpp"

namespace strapdown {

class DeviationCard {
 public:
  struct Row {
    double for_deg = 0.0;       // magnetic heading wanted
    double steer_deg = 0.0;     // corrected compass heading to steer for it (for + residual)
    double residual_deg = 0.0;  // after correction: corrected indicated - magnetic
    double removed_deg = 0.0;   // the deviation the node removes there, delta(psi)
    bool measured = false;      // a swing point within 1 deg; else interpolated between points
  };
  static constexpr std::size_t kRows = 12;

  // title: the first line (node, sensor, date). The swing and its fit must be the same.
  DeviationCard(const CompassSwing& swing, const SwingFit& fit, std::string title);

  const std::array<Row, kRows>& rows() const { return rows_; }
  std::string text() const;
  // Each writes `path` whole or not at all (a temporary renamed into place); false and `error`
  // set on failure.
  bool write_png(const std::string& path, std::string& error) const;
  bool write_pdf(const std::string& path, std::string& error) const;

 private:
  bool write(const std::string& path, bool pdf, std::string& error) const;

  const CompassSwing& swing_;
  const SwingFit& fit_;
  std::string title_;
  std::array<Row, kRows> rows_{};
};

}  // namespace strapdown
