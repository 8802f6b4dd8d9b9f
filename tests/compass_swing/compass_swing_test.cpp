// compass_swing: the A-E least-squares fit, its refusals, and a swing of the simulated node.
#include "libraries/compass_swing/compass_swing.hpp"

#include <gtest/gtest.h>

#include <random>

#include "interfaces/frames.hpp"
#include "libraries/motion_gates/motion_gates.hpp"
#include "tests/support/simulated_node.hpp"

using namespace strapdown;

namespace {

const DeviationCoefficients kKnown{1.5, -2.0, 0.8, 0.6, -0.4};

// A point whose indicated heading is `indicated` with the known deviation: magnetic = indicated
// - delta(indicated), plus the noise of reading the rose (or of the averaged heading).
SwingPoint point_at(double indicated_deg, const DeviationCoefficients& d, double noise_deg = 0.0) {
  return {wrap_360(indicated_deg - d.at_deg(indicated_deg) + noise_deg), indicated_deg};
}

class FixedTable final : public CalibrationSource {
 public:
  const Calibration& active() const override { return table; }
  Calibration table{};
};

}  // namespace

TEST(CompassSwing, NoiseFreeTwelvePointsRecoverTheFiveCoefficientsExactly) {
  CompassSwing swing;
  for (int i = 0; i < 12; ++i) ASSERT_TRUE(swing.add(point_at(30.0 * i + 1.0, kKnown)));
  const SwingFit f = swing.fit();
  ASSERT_TRUE(f.ok) << f.reason;
  EXPECT_NEAR(f.coefficients.a_deg, 1.5, 1e-9);
  EXPECT_NEAR(f.coefficients.b_deg, -2.0, 1e-9);
  EXPECT_NEAR(f.coefficients.c_deg, 0.8, 1e-9);
  EXPECT_NEAR(f.coefficients.d_deg, 0.6, 1e-9);
  EXPECT_NEAR(f.coefficients.e_deg, -0.4, 1e-9);
  EXPECT_LT(f.max_residual_deg, 1e-9);
  EXPECT_GT(f.rms_deviation_before_deg, 1.5);
}

TEST(CompassSwing, TwelveNoisyHeadingsRecoverTheCoefficientsWithinFiveSigma) {
  // 0.1 deg rms noise per point. For 12 equally spaced points the least-squares standard error
  // is sigma/sqrt(12) = 0.029 deg for A and sigma*sqrt(2/12) = 0.041 deg for B..E: 0.2 deg is
  // 4.9 sigma for B..E (7 sigma for A); the worst of 1000 estimates (200 swings x 5) is expected
  // near 3.5 sigma = 0.14 deg, and a bias of the fit (e.g. fitted against the magnetic instead of
  // the indicated heading: 2 deg x 2 deg/rad = 0.07 deg) would push it past.
  std::mt19937_64 rng(2026);
  std::normal_distribution<double> noise(0.0, 0.1);
  double worst = 0.0, rms_sum = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    CompassSwing swing;
    for (int i = 0; i < 12; ++i) swing.add(point_at(30.0 * i, kKnown, noise(rng)));
    const SwingFit f = swing.fit();
    ASSERT_TRUE(f.ok) << f.reason;
    const DeviationCoefficients& c = f.coefficients;
    for (double e : {c.a_deg - 1.5, c.b_deg + 2.0, c.c_deg - 0.8, c.d_deg - 0.6, c.e_deg + 0.4}) worst = std::max(worst, std::abs(e));
    rms_sum += f.rms_residual_deg;
  }
  EXPECT_LT(worst, 0.2);
  // The residual after correction is the noise left over: sigma * sqrt((12 - 5) / 12) = 0.076.
  EXPECT_NEAR(rms_sum / 200.0, 0.076, 0.01);
}

TEST(CompassSwing, EightHeadingsAreEnoughAndOneSkippedStillFits) {
  CompassSwing eight;
  for (int i = 0; i < 8; ++i) eight.add(point_at(45.0 * i, kKnown));
  EXPECT_TRUE(eight.fit().ok);
  EXPECT_NEAR(eight.fit().coefficients.d_deg, 0.6, 1e-9);
  CompassSwing seven;
  for (int i = 0; i < 8; ++i) {
    if (i != 3) seven.add(point_at(45.0 * i, kKnown));
  }
  EXPECT_TRUE(seven.fit().ok) << seven.fit().reason;
}

TEST(CompassSwing, TooFewHeadingsOrAGapInTheRoseIsRefusedWithAReason) {
  CompassSwing few;
  for (int i = 0; i < 5; ++i) few.add(point_at(72.0 * i, kKnown));
  EXPECT_FALSE(few.fit().ok);
  EXPECT_NE(few.fit().reason.find("too few headings"), std::string::npos);
  CompassSwing half;  // all on the eastern half of the rose
  for (int i = 0; i < 8; ++i) half.add(point_at(10.0 + 22.0 * i, kKnown));
  EXPECT_FALSE(half.fit().ok);
  EXPECT_NE(half.fit().reason.find("gap"), std::string::npos) << half.fit().reason;
}

TEST(CompassSwing, ANonFinitePointIsNotTakenAndRedoDropsTheLast) {
  CompassSwing swing;
  EXPECT_FALSE(swing.add({std::nan(""), 10.0}));
  EXPECT_FALSE(swing.add({10.0, std::numeric_limits<double>::infinity()}));
  EXPECT_EQ(swing.size(), 0u);
  EXPECT_FALSE(swing.drop_last());
  EXPECT_TRUE(swing.add({10.0, 11.0}));
  EXPECT_TRUE(swing.drop_last());
  EXPECT_EQ(swing.size(), 0u);
}

// The simulated node with an iron error its calibration did not remove: a 2 deg misaligned
// mounting (A), 12 mG of hard iron fore-and-aft (B) and 4 % of unequal soft iron (D). The swing
// at 12 headings, then the node run with the coefficients at 24 other headings: the residual
// after correction is below 0.25 deg everywhere, from a deviation of over 2 deg before.
TEST(CompassSwing, ASwingOfTheSimulatedNodeRemovesAnInjectedDeviation) {
  NodeConfig config;
  const double a = deg_to_rad(2.0);
  // Field as the sensor sees it: rotated by the mounting, scaled by the uncorrected soft iron.
  const Eigen::Matrix3d rotation = (Eigen::Matrix3d() << std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1).finished();
  const Eigen::Matrix3d soft = Eigen::Vector3d(1.02, 0.98, 1.0).asDiagonal();
  const Eigen::Matrix3d installed = soft * rotation;
  config.sim.soft_iron.assign(9, 0.0);  // row-major
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) config.sim.soft_iron[static_cast<std::size_t>(3 * r + c)] = installed(r, c);
  config.sim.hard_iron_G = {0.012, 0.0, 0.0};
  FixedTable calibrated;
  calibrated.table.calibrated = true;  // the iron calibration that missed it

  const MotionGates gates(config.monitor);
  auto indicated_at = [&](double heading_deg, std::uint32_t seed) {
    strapdown::testing::SimulatedNodeOptions o;
    o.flight.kind = sim::ProfileKind::kStatic;
    o.flight.heading_deg = heading_deg;
    o.flight.seed = seed;
    o.wall_clock_timer = false;
    o.calibration = &calibrated;
    strapdown::testing::SimulatedNode n(config, o);
    double s = 0, c = 0;
    int taken = 0;
    for (int frame = 0; frame < 2000 && taken < 500; ++frame) {  // 5 s averaged at rest
      n.run(1);
      const AttitudeSolution& sol = n.node.latest();
      if (!sol.heading_valid || !gates.at_rest(sol, true)) continue;
      s += std::sin(deg_to_rad(sol.heading_mag_deg));
      c += std::cos(deg_to_rad(sol.heading_mag_deg));
      ++taken;
    }
    EXPECT_EQ(taken, 500) << "never at rest at " << heading_deg;
    return wrap_360(rad_to_deg(std::atan2(s, c)));
  };
  CompassSwing swing;
  double largest_before = 0;
  for (int i = 0; i < 12; ++i) {
    const double h = 30.0 * i;
    const double ind = indicated_at(h, 100u + static_cast<std::uint32_t>(i));
    largest_before = std::max(largest_before, std::abs(wrap_180(ind - h)));
    swing.add({h, ind});
  }
  const SwingFit f = swing.fit();
  ASSERT_TRUE(f.ok) << f.reason;
  std::printf("injected: A %+.2f B %+.2f C %+.2f D %+.2f E %+.2f deg; before max %.2f; in-sample after rms %.3f max %.3f deg\n",
              f.coefficients.a_deg, f.coefficients.b_deg, f.coefficients.c_deg, f.coefficients.d_deg, f.coefficients.e_deg,
              largest_before, f.rms_residual_deg, f.max_residual_deg);
  EXPECT_GT(largest_before, 2.0);
  EXPECT_NEAR(std::abs(f.coefficients.a_deg), 2.0, 0.2);  // the mounting shows as A
  EXPECT_GT(std::abs(f.coefficients.b_deg), 1.0);          // the hard iron as B
  EXPECT_GT(std::abs(f.coefficients.d_deg), 0.5);          // the unequal soft iron as D
  EXPECT_LT(f.max_residual_deg, 0.25);

  calibrated.table.deviation = f.coefficients;  // now applied by the node, in the loop
  double worst_after = 0;
  for (int i = 0; i < 24; ++i) {
    const double h = 7.5 + 15.0 * i;  // none of them a swing heading
    worst_after = std::max(worst_after, std::abs(wrap_180(indicated_at(h, 500u + static_cast<std::uint32_t>(i)) - h)));
  }
  std::printf("out of sample, 24 headings with the coefficients applied: max residual %.3f deg\n", worst_after);
  EXPECT_LT(worst_after, 0.25);
}
