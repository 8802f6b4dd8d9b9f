// strapdown calibrate / calibration show|check / replay --calibration through the real binary.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "tests/support/csv_table.hpp"

using namespace strapdown::testing;
using ::testing::HasSubstr;

namespace {

// 400 mG of hard iron on a 500 mG field needs more than the 12-bit +/-800 mG ADC: 13 bits over
// +/-1.6 G keeps 0.39 mG per count.
const char* kInstalled = " --hard-iron-mG 400,-350,250 --soft-iron 1.1,0.05,-0.03,0.05,0.92,0.04,-0.03,0.04,1.05";

std::string write_config(const TempDir& dir, const std::string& extra = "") {
  const std::string path = dir.file("node.toml");
  // Per-sample solutions (no low-pass): the tests compare every sample of a tilt sweep with the truth.
  std::ofstream(path) << "[mag]\nadc_bits = 13\nadc_ref_V = 1.024\nmax_field_G = 2.0\n[attitude]\nfilter_tau_s = 0.0\n" << extra;
  return path;
}

double heading_rms(const std::string& solution, const std::string& truth) {
  const std::vector<Row> s = read_csv(solution), t = read_csv(truth);
  EXPECT_EQ(s.size(), t.size());
  double sum = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    double d = std::fmod(s[i].at("heading_mag_deg") - t[i].at("heading_mag_deg") + 540.0, 360.0) - 180.0;
    sum += d * d;
  }
  return std::sqrt(sum / static_cast<double>(s.size()));
}

}  // namespace

TEST(CalibrateCommand, TumbleCalibrationIsAcceptedCommittedAndFixesTheTiltedHeadingInReplay) {
  TempDir dir;
  const std::string config = write_config(dir);
  std::string out;
  ASSERT_EQ(run_strapdown("simulate --profile tumble --duration 120 --config " + config + kInstalled + " --output " +
                          dir.file("tumble.csv"), &out), 0) << out;
  ASSERT_EQ(run_strapdown("calibrate --input " + dir.file("tumble.csv") + " --output " + dir.file("cal.bin") +
                          " --expected-field-G 0.5 --config " + config, &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("ACCEPTED: written to"));
  EXPECT_THAT(out, HasSubstr("rms residual"));
  EXPECT_THAT(out, HasSubstr("measured noise"));  // acceptance relative to the sensor and the field
  ASSERT_EQ(run_strapdown("calibration show " + dir.file("cal.bin"), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("slot A: valid, sequence 1"));
  EXPECT_THAT(out, HasSubstr("slot B: invalid: missing"));
  EXPECT_THAT(out, HasSubstr("active: slot A, sequence 1"));
  EXPECT_EQ(run_strapdown("calibration check " + dir.file("cal.bin"), &out), 0) << out;

  ASSERT_EQ(run_strapdown("simulate --profile tilt-sweep --tilt-limit-deg 45 --duration 60 --config " + config + kInstalled +
                          " --output " + dir.file("sweep.csv") + " --truth " + dir.file("truth.csv"), &out), 0) << out;
  ASSERT_EQ(run_strapdown("replay --input " + dir.file("sweep.csv") + " --output " + dir.file("raw.csv") + " --config " + config,
                          &out), 0) << out;
  ASSERT_EQ(run_strapdown("replay --input " + dir.file("sweep.csv") + " --output " + dir.file("cal.csv") + " --config " +
                          config + " --calibration " + dir.file("cal.bin"), &out), 0) << out;
  const double raw = heading_rms(dir.file("raw.csv"), dir.file("truth.csv"));
  const double calibrated = heading_rms(dir.file("cal.csv"), dir.file("truth.csv"));
  EXPECT_GT(raw, 10.0);
  EXPECT_LT(calibrated, 0.5);
}

TEST(CalibrateCommand, ASecondCalibrationGoesToTheOtherSlot) {
  TempDir dir;
  const std::string config = write_config(dir);
  std::string out;
  ASSERT_EQ(run_strapdown("simulate --profile tumble --duration 120 --config " + config + kInstalled + " --output " +
                          dir.file("tumble.csv"), &out), 0) << out;
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(run_strapdown("calibrate --input " + dir.file("tumble.csv") + " --output " + dir.file("cal.bin") +
                            " --config " + config, &out), 0) << out;
  }
  ASSERT_EQ(run_strapdown("calibration show " + dir.file("cal.bin"), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("slot A: valid, sequence 1"));
  EXPECT_THAT(out, HasSubstr("slot B: valid, sequence 2"));
  EXPECT_THAT(out, HasSubstr("active: slot B, sequence 2"));
}

TEST(CalibrateCommand, ALevelSwingIsRejectedForTheEllipsoidWithExitOneAndTheReason) {
  TempDir dir;
  std::string out;
  ASSERT_EQ(run_strapdown("simulate --profile swing --duration 70 --output " + dir.file("swing.csv"), &out), 0) << out;
  EXPECT_EQ(run_strapdown("calibrate --input " + dir.file("swing.csv") + " --output " + dir.file("cal.bin"), &out), 1);
  EXPECT_THAT(out, HasSubstr("use --method planar or tumble the unit"));
  EXPECT_EQ(run_strapdown("calibration check " + dir.file("cal.bin"), &out), 1);  // nothing was written
  EXPECT_EQ(run_strapdown("calibrate --method planar --input " + dir.file("swing.csv") + " --output " + dir.file("cal.bin"), &out),
            0) << out;
}

TEST(CalibrateCommand, AMalformedCsvIsBadInputNamingTheLine) {
  TempDir dir;
  std::ofstream(dir.file("bad.csv")) << "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C\n"
                                     << "0.00,0.2,0.0,0.4,0,0,-1,20\n0.01,0.2,oops,0.4,0,0,-1,20\n";
  std::string out;
  EXPECT_EQ(run_strapdown("calibrate --input " + dir.file("bad.csv") + " --output " + dir.file("cal.bin"), &out), 2);
  EXPECT_THAT(out, HasSubstr("line 3"));
}

TEST(CalibrateCommand, CheckFailsAndShowExplainsForAFileOfZeros) {
  TempDir dir;
  std::ofstream(dir.file("zeros.bin"), std::ios::binary) << std::string(1024, '\0');
  std::string out;
  EXPECT_EQ(run_strapdown("calibration check " + dir.file("zeros.bin"), &out), 1);
  EXPECT_EQ(run_strapdown("calibration show " + dir.file("zeros.bin"), &out), 0);
  EXPECT_THAT(out, HasSubstr("slot A: invalid: empty"));
  EXPECT_THAT(out, HasSubstr("active: none -- identity calibration"));
}

TEST(CalibrateCommand, AStoreMadeForAnotherSensorIsRejectedByShowAndReplay) {
  TempDir dir;
  const std::string config = write_config(dir);
  const std::string other = dir.file("other.toml");
  std::ofstream(other) << "[calibration]\nsensor_id = \"unit-9\"\n";
  std::string out;
  ASSERT_EQ(run_strapdown("simulate --profile tumble --duration 120 --config " + config + kInstalled + " --output " +
                          dir.file("tumble.csv"), &out), 0) << out;
  ASSERT_EQ(run_strapdown("calibrate --input " + dir.file("tumble.csv") + " --output " + dir.file("cal.bin") + " --config " + config,
                          &out), 0) << out;
  ASSERT_EQ(run_strapdown("calibration show " + dir.file("cal.bin") + " --config " + other, &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("made for another sensor, sequence 1 'strapdown-0001' -- rejected"));
  EXPECT_EQ(run_strapdown("calibration check " + dir.file("cal.bin") + " --config " + other, &out), 1);
  EXPECT_EQ(run_strapdown("replay --input " + dir.file("tumble.csv") + " --output " + dir.file("s.csv") + " --config " + other +
                          " --calibration " + dir.file("cal.bin"), &out), 2);
  EXPECT_THAT(out, HasSubstr("made for another sensor"));
}

TEST(CalibrateCommand, AnExplicitResidualLimitStillRefusesAFitAboveIt) {
  TempDir dir;
  std::string out;
  ASSERT_EQ(run_strapdown("simulate --profile tumble --duration 120 --output " + dir.file("tumble.csv"), &out), 0) << out;
  EXPECT_EQ(run_strapdown("calibrate --input " + dir.file("tumble.csv") + " --output " + dir.file("cal.bin") +
                          " --max-rms-mG 0.01", &out), 1) << out;
  EXPECT_THAT(out, HasSubstr("(--max-rms-mG)"));
}

TEST(CalibrateCommand, HardIronNearTheEarthFieldOnTheDefaultAdcIsAcceptedWithTheSaturatedSamplesLeftOut) {
  // The default 12-bit +/-800 mG head (the note's design): 400 mG on x plus the 500 mG field
  // clips at a rail. Those samples are flagged in the file's flags column; calibrate leaves them
  // out and says how many (it refused this tumble at 13.4 mG when it ignored the column).
  TempDir dir;
  std::string out;
  ASSERT_EQ(run_strapdown("simulate --profile tumble --duration 120 --hard-iron-mG 400,-350,250 --output " + dir.file("tumble.csv"),
                          &out), 0) << out;
  ASSERT_EQ(run_strapdown("calibrate --input " + dir.file("tumble.csv") + " --output " + dir.file("cal.bin") +
                          " --expected-field-G 0.5", &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("ACCEPTED: written to"));
  EXPECT_THAT(out, ::testing::ContainsRegex("left out [1-9][0-9]* samples flagged saturated"));
  EXPECT_THAT(out, HasSubstr("hard iron              400.0 -350.1 249.8 mG"));
}

TEST(CalibrateCommand, AFileWithoutAFlagsColumnSaysSaturationCannotBeSeen) {
  TempDir dir;
  std::string out;
  ASSERT_EQ(run_strapdown("simulate --profile tumble --duration 60 --output " + dir.file("tumble.csv"), &out), 0) << out;
  // The same file without its flags column (the last one): what a foreign recorder writes.
  const std::vector<Row> rows = read_csv(dir.file("tumble.csv"));
  {
    std::ofstream f(dir.file("plain.csv"));
    f << "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C\n";
    f.precision(17);
    for (const Row& r : rows) {
      f << r.at("time_s") << ',' << r.at("mag_x_G") << ',' << r.at("mag_y_G") << ',' << r.at("mag_z_G") << ',' << r.at("acc_x_g")
        << ',' << r.at("acc_y_g") << ',' << r.at("acc_z_g") << ',' << r.at("temp_C") << '\n';
    }
  }
  run_strapdown("calibrate --input " + dir.file("plain.csv") + " --output " + dir.file("cal.bin"), &out);
  EXPECT_THAT(out, HasSubstr("no flags column: samples saturated at an ADC rail cannot be told apart"));
}

// The alignment fit needs the iron correction first; with none in the store, `--method alignment`
// fits the ellipsoid from the same tumble itself and commits both (a user with one tumble and one
// command gets both parts). The tilted heading is then as right as after the two-step procedure.
TEST(CalibrateCommand, AlignmentOnAStoreWithoutIronFitsTheEllipsoidFromTheSameTumbleFirst) {
  TempDir dir;
  const std::string config = write_config(dir);
  std::string out;
  ASSERT_EQ(run_strapdown("simulate --profile tumble --duration 120 --config " + config + kInstalled + " --output " +
                          dir.file("tumble.csv"), &out), 0) << out;
  ASSERT_EQ(run_strapdown("calibrate --method alignment --input " + dir.file("tumble.csv") + " --output " +
                          dir.file("cal.bin") + " --expected-field-G 0.5 --config " + config, &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("no hard/soft-iron calibration in"));
  EXPECT_THAT(out, HasSubstr("method ellipsoid"));
  EXPECT_THAT(out, HasSubstr("method alignment"));
  EXPECT_THAT(out, HasSubstr("ACCEPTED: written to"));
  EXPECT_THAT(out, ::testing::ContainsRegex("hard iron +400\\.0 -350\\.0 (249\\.[89]|250\\.[01]) mG"));  // within 0.2 mG
  ASSERT_EQ(run_strapdown("simulate --profile tilt-sweep --tilt-limit-deg 45 --duration 60 --config " + config + kInstalled +
                          " --output " + dir.file("sweep.csv") + " --truth " + dir.file("truth.csv"), &out), 0) << out;
  ASSERT_EQ(run_strapdown("replay --input " + dir.file("sweep.csv") + " --output " + dir.file("cal.csv") + " --config " +
                          config + " --calibration " + dir.file("cal.bin"), &out), 0) << out;
  EXPECT_LT(heading_rms(dir.file("cal.csv"), dir.file("truth.csv")), 0.5);

  // A tumble the iron fit refuses (a level swing: no coverage) is refused, and nothing is written.
  ASSERT_EQ(run_strapdown("simulate --profile swing --duration 70 --output " + dir.file("swing.csv"), &out), 0) << out;
  EXPECT_EQ(run_strapdown("calibrate --method alignment --input " + dir.file("swing.csv") + " --output " +
                          dir.file("cal2.bin"), &out), 1);
  EXPECT_THAT(out, HasSubstr("REJECTED"));
  EXPECT_EQ(run_strapdown("calibration check " + dir.file("cal2.bin"), &out), 1);
}
