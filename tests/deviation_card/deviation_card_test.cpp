// deviation_card: the text table (FOR / STEER every 30 deg, residual after correction) and the
// PNG and PDF files.
#include "libraries/deviation_card/deviation_card.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "interfaces/frames.hpp"
#include "tests/support/csv_table.hpp"

using namespace strapdown;
using ::testing::HasSubstr;

namespace {

const DeviationCoefficients kKnown{1.0, -1.5, 0.5, 0.4, -0.3};

// A swing whose residual after the fit is known: the known deviation plus a residual pattern
// the five coefficients cannot absorb (a 3rd harmonic, 0.2 deg).
CompassSwing swing_of(int count) {
  CompassSwing swing;
  for (int i = 0; i < count; ++i) {
    const double magnetic = 360.0 * i / count;  // the rose's lines
    // What the compass indicates there: ind = magnetic + delta(ind) + extra(ind), by iteration
    // (a contraction: the deviation changes by far less than a degree per degree).
    double ind = magnetic;
    for (int k = 0; k < 60; ++k) ind = magnetic + kKnown.at_deg(ind) + 0.2 * std::sin(3.0 * deg_to_rad(ind));
    swing.add({magnetic, wrap_360(ind)});
  }
  return swing;
}

std::string head_of(const std::string& path, std::size_t n) {
  std::ifstream in(path, std::ios::binary);
  std::string bytes(n, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(n));
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  return bytes;
}

}  // namespace

TEST(DeviationCard, TheTextHasForAndSteerAtEvery30DegreesWithTheResidual) {
  const CompassSwing swing = swing_of(12);
  const SwingFit fit = swing.fit();
  ASSERT_TRUE(fit.ok);
  const DeviationCard card(swing, fit, "sensor unit-42, swung 2026-12-16");
  const std::string text = card.text();
  EXPECT_THAT(text, HasSubstr("DEVIATION CARD  sensor unit-42, swung 2026-12-16"));
  EXPECT_THAT(text, HasSubstr(" FOR   STEER   residual"));
  EXPECT_THAT(text, HasSubstr("A +1.00  B -1.50  C +0.50  D +0.40  E -0.30"));
  EXPECT_THAT(text, HasSubstr("swing: 12 headings"));
  for (int h = 0; h < 360; h += 30) {
    char row[8];
    std::snprintf(row, sizeof row, "\n %03d ", h);
    EXPECT_THAT(text, HasSubstr(row)) << h;
  }
  EXPECT_THAT(text, ::testing::Not(HasSubstr("interpolated")));  // 12 points: every row measured
  // Each row's residual is the swing's residual at that heading, and STEER = FOR + residual.
  const auto& rows = card.rows();
  ASSERT_EQ(rows.size(), 12u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_TRUE(rows[i].measured) << i;
    EXPECT_NEAR(rows[i].residual_deg, fit.residual_deg[i], 1e-12) << i;
    EXPECT_NEAR(wrap_180(rows[i].steer_deg - rows[i].for_deg - rows[i].residual_deg), 0.0, 1e-12);
  }
  EXPECT_GT(fit.max_residual_deg, 0.15);
  EXPECT_LT(fit.max_residual_deg, 0.25);
}

TEST(DeviationCard, AnEightPointSwingMarksTheRowsBetweenItsHeadingsInterpolated) {
  const CompassSwing swing = swing_of(8);
  const SwingFit fit = swing.fit();
  ASSERT_TRUE(fit.ok);
  const DeviationCard card(swing, fit, "eight");
  int measured = 0;
  for (const auto& r : card.rows()) measured += r.measured ? 1 : 0;
  EXPECT_EQ(measured, 4);  // 000, 090, 180, 270 are swing headings; 030, 060 ... are not
  EXPECT_THAT(card.text(), HasSubstr("* between swing headings: interpolated"));
}

TEST(DeviationCard, PngAndPdfAreWrittenNonEmptyWithTheirMagicBytes) {
  strapdown::testing::TempDir dir;
  const CompassSwing swing = swing_of(12);
  const SwingFit fit = swing.fit();
  const DeviationCard card(swing, fit, "files");
  std::string error;
  ASSERT_TRUE(card.write_png(dir.file("card.png"), error)) << error;
  ASSERT_TRUE(card.write_pdf(dir.file("card.pdf"), error)) << error;
  EXPECT_EQ(head_of(dir.file("card.png"), 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(head_of(dir.file("card.pdf"), 5), "%PDF-");
  EXPECT_GT(std::filesystem::file_size(dir.file("card.png")), 10000u);
  EXPECT_GT(std::filesystem::file_size(dir.file("card.pdf")), 1000u);
  EXPECT_FALSE(std::filesystem::exists(dir.file("card.png.tmp")));
}

TEST(DeviationCard, AnUnwritablePathIsAnErrorNamingItAndLeavesNothing) {
  strapdown::testing::TempDir dir;
  const CompassSwing swing = swing_of(12);
  const SwingFit fit = swing.fit();
  const DeviationCard card(swing, fit, "none");
  std::string error;
  const std::string path = dir.file("no-such-folder/card.png");
  EXPECT_FALSE(card.write_png(path, error));
  EXPECT_THAT(error, HasSubstr(path));
  EXPECT_FALSE(card.write_pdf(dir.file("no-such-folder/card.pdf"), error));
  EXPECT_THAT(error, HasSubstr("card.pdf"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("no-such-folder")));
}
