// The geomagnetic model through the real binary: simulate (the Earth field from the model at a
// place and date) -> replay (the node at the same place) -> solution.csv; and `strapdown
// declination`. Flag bits: interfaces/flags.hpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "interfaces/flags.hpp"
#include "interfaces/frames.hpp"
#include "tests/support/csv_table.hpp"

using namespace strapdown::testing;
using strapdown::wrap_180;

namespace {

constexpr unsigned kMagDisturbance = strapdown::flag::kMagDisturbance, kBlackout = strapdown::flag::kBlackout,
                   kCaution = strapdown::flag::kCaution, kModelExpired = strapdown::flag::kModelExpired,
                   kNoPosition = strapdown::flag::kNoPosition;

std::string place_args(double lat, double lon, double year, double alt_km = 0.0) {
  char args[160];
  std::snprintf(args, sizeof args, "--lat %.4f --lon %.4f --alt-km %.3f --year %.4f", lat, lon, alt_km, year);
  return args;
}

unsigned flags(const Row& r) { return static_cast<unsigned>(r.at("flags")); }

// The field checks judge the calibrated field only: a calibration store made as a user would, a
// tumble at the place and the node's ellipsoid fit.
std::string calibrate_at(const TempDir& dir, const std::string& where) {
  std::string out;
  EXPECT_EQ(run_strapdown("simulate --profile tumble --duration 120 --rate 100 " + where + " --output " +
                              dir.file("tumble.csv"), &out), 0) << out;
  EXPECT_EQ(run_strapdown("calibrate --input " + dir.file("tumble.csv") + " --output " + dir.file("cal.bin") +
                              " --method ellipsoid", &out), 0) << out;
  return dir.file("cal.bin");
}

double json_number(const std::string& json, const std::string& key) {
  const std::size_t at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) return NAN;
  return std::strtod(json.c_str() + at + key.size() + 4, nullptr);
}

// The sweeps compare every sample with the truth while the body rotates: per sample, without
// the low-pass (its 0.2 s delay is an error against the truth then, and is gated in flight).
std::string per_sample(const TempDir& dir) {
  std::ofstream(dir.file("per_sample.toml")) << "[attitude]\nfilter_tau_s = 0.0\n";
  return " --config " + dir.file("per_sample.toml");
}

struct Place {
  const char* name;
  double lat, lon, year;
  double published_D_deg;  // NOAA's WMM2025 test value, or NAN where none is published
};

}  // namespace

TEST(GeomagneticEndToEnd, TrueHeadingFollowsTheTruthAtPlacesAroundTheWorld) {
  const Place places[] = {
      {"80S 240E (NOAA test point)", -80.0, 240.0, 2025.0, 68.78},  // southern, very large declination
      {"equator 120E (NOAA test point)", 0.0, 120.0, 2025.0, -0.16},
      {"80N 0E (NOAA test point)", 80.0, 0.0, 2027.5, 2.59},
      {"Christchurch", -43.5, 172.6, 2026.5, NAN},
      {"Ottawa", 45.4, -75.7, 2026.5, NAN},
      {"Cape Town", -33.9, 18.4, 2028.0, NAN},
  };
  std::printf("%-32s %10s %14s %14s\n", "place", "D deg", "max err deg", "rms err deg");
  for (const Place& p : places) {
    TempDir dir;
    const std::string where = place_args(p.lat, p.lon, p.year);
    const FlightRecord r = simulate_and_replay(
        dir, "--profile tilt-sweep --tilt-limit-deg 40 --duration 60 --rate 100 --sensor-errors none " + where,
        where + per_sample(dir));
    ASSERT_FALSE(r.solution.empty()) << p.name;
    double max_err = 0, sum = 0;
    int disturbed = 0;
    for (std::size_t i = 0; i < r.solution.size(); ++i) {
      const double e = std::abs(wrap_180(r.solution[i].at("heading_true_deg") - r.truth[i].at("heading_true_deg")));
      max_err = std::max(max_err, e);
      sum += e * e;
      if (flags(r.solution[i]) & (kMagDisturbance | kNoPosition)) ++disturbed;
      ASSERT_GE(r.solution[i].at("heading_true_deg"), 0.0);
      ASSERT_LT(r.solution[i].at("heading_true_deg"), 360.0);
    }
    const double declination = r.solution.back().at("declination_deg");
    std::printf("%-32s %10.3f %14.2e %14.2e\n", p.name, declination, max_err,
                std::sqrt(sum / static_cast<double>(r.solution.size())));
    EXPECT_LT(max_err, 0.01) << p.name;
    EXPECT_EQ(disturbed, 0) << p.name;
    EXPECT_NEAR(declination, r.truth.back().at("declination_deg"), 1e-4) << p.name;
    if (!std::isnan(p.published_D_deg)) {
      EXPECT_NEAR(declination, p.published_D_deg, 0.01) << p.name;
    }
  }
}

TEST(GeomagneticEndToEnd, TrueHeadingWithTable1SensorErrorsStaysWithinHalfADegree) {
  TempDir dir;
  const std::string where = place_args(-43.5, 172.6, 2026.5);  // Christchurch: D ~ +24.6, dip ~ -68.6
  const FlightRecord r = simulate_and_replay(dir, "--profile tilt-sweep --tilt-limit-deg 30 --duration 60 --rate 100 " + where, where + per_sample(dir));
  double sum = 0;
  int disturbed = 0;
  for (std::size_t i = 0; i < r.solution.size(); ++i) {
    const double e = wrap_180(r.solution[i].at("heading_true_deg") - r.truth[i].at("heading_true_deg"));
    sum += e * e;
    if (flags(r.solution[i]) & kMagDisturbance) ++disturbed;
  }
  const double rms = std::sqrt(sum / static_cast<double>(r.solution.size()));
  std::printf("Christchurch, Table 1 errors: true heading rms error %.3f deg\n", rms);
  EXPECT_LT(rms, 0.5);
  EXPECT_EQ(disturbed, 0);
}

TEST(GeomagneticEndToEnd, StandingStillAtAKnownPlaceTheTrueHeadingIsValid) {
  TempDir dir;
  const std::string where = place_args(-33.9, 18.4, 2026.0);  // Cape Town, D ~ -26.5
  const FlightRecord r = simulate_and_replay(dir, "--profile static --heading-deg 15 --duration 10 --rate 100 " + where, where);
  int invalid = 0;
  for (const Row& s : r.solution) {
    if (s.at("time_s") > 2.9 && (s.at("heading_true_valid") == 0 || s.at("heading_valid") == 0)) ++invalid;  // window + hold
  }
  EXPECT_EQ(invalid, 0);
  EXPECT_NEAR(r.solution.back().at("heading_true_deg"), 15.0, 0.5);
  EXPECT_NEAR(r.solution.back().at("heading_mag_deg"), 15.0 + 26.5, 0.8);
}

TEST(GeomagneticEndToEnd, NearTheMagneticPolesTheBlackoutMakesEveryHeadingInvalid) {
  for (const std::string& where : {place_args(85.0, 140.0, 2026.0), place_args(-64.0, 137.0, 2026.0)}) {
    TempDir dir;
    const FlightRecord r = simulate_and_replay(dir, "--profile static --heading-deg 80 --duration 10 --rate 100 " + where, where);
    ASSERT_FALSE(r.solution.empty());
    int not_blackout = 0, valid = 0;
    for (const Row& s : r.solution) {
      if (!(flags(s) & kBlackout)) ++not_blackout;
      if (s.at("heading_valid") != 0 || s.at("heading_true_valid") != 0) ++valid;
    }
    EXPECT_EQ(not_blackout, 0) << where;
    EXPECT_EQ(valid, 0) << where;
  }
}

TEST(GeomagneticEndToEnd, InTheCautionZoneEverySolutionCarriesTheCautionFlag) {
  TempDir dir;
  // H ~ 2400 nT, dip ~ 87.5: the Table 1 field noise alone moves the heading by about a degree a
  // sample there (the turn gate then often fires): what the caution warns of. Not a blackout.
  const std::string where = place_args(78.0, -100.0, 2026.0);
  const FlightRecord r = simulate_and_replay(dir, "--profile static --heading-deg 80 --duration 10 --rate 100 " + where, where);
  ASSERT_FALSE(r.solution.empty());
  int caution = 0, blackout = 0;
  double sum_error = 0;
  for (const Row& s : r.solution) {
    caution += (flags(s) & kCaution) ? 1 : 0;
    blackout += (flags(s) & kBlackout) ? 1 : 0;
    sum_error += wrap_180(s.at("heading_true_deg") - 80.0);
  }
  EXPECT_EQ(caution, static_cast<int>(r.solution.size()));
  EXPECT_EQ(blackout, 0);
  const double mean_error = sum_error / static_cast<double>(r.solution.size());
  std::printf("caution zone (78N 100W): mean true heading error %.2f deg\n", mean_error);
  EXPECT_LT(std::abs(mean_error), 2.0);
}

namespace {
// A static flight at Ottawa with `disturbance` (body mG) appearing at 20 s: the first time the
// disturbance flag is raised, and how many rows before 20 s had it.
struct DisturbanceRun {
  double first_flag_s = -1;
  int flagged_before = 0;
  int valid_after = 0;
};
DisturbanceRun run_with_disturbance(const std::string& disturbance_mG) {
  TempDir dir;
  const std::string where = place_args(45.4, -75.7, 2026.5);
  const std::string calibration = calibrate_at(dir, where);
  const FlightRecord r = simulate_and_replay(
      dir, "--profile static --heading-deg 30 --duration 40 --rate 100 --disturbance-mG " + disturbance_mG +
               " --disturbance-from-s 20 " + where,
      where + " --calibration " + calibration);
  DisturbanceRun d;
  for (const Row& s : r.solution) {
    const double t = s.at("time_s");
    const bool flagged = flags(s) & kMagDisturbance;
    if (t < 20.0 && flagged) ++d.flagged_before;
    if (t >= 20.0 && flagged && d.first_flag_s < 0) d.first_flag_s = t;
    if (t >= 20.3 && s.at("heading_valid") != 0) ++d.valid_after;  // after the low-pass's 0.2 s delay
  }
  return d;
}
}  // namespace

TEST(GeomagneticEndToEnd, AFerrousObjectChangingTheFieldStrengthIsFlaggedAsADisturbance) {
  // 60 mG along body z (down): |F| of ~534 mG grows by ~56 mG, 10.5 % > 8 %.
  const DisturbanceRun d = run_with_disturbance("0,0,60");
  EXPECT_EQ(d.flagged_before, 0);
  EXPECT_GE(d.first_flag_s, 20.0);
  EXPECT_LT(d.first_flag_s, 20.0 + 0.3);  // the low-pass (2 x 0.1 s) delays the step a little
  EXPECT_EQ(d.valid_after, 0);
}

TEST(GeomagneticEndToEnd, AFerrousObjectTiltingTheFieldIsFlaggedByTheDip) {
  // 50 mG along body x at true heading 30 (magnetic ~43): |F| grows by ~2.7 % only (within 8 %),
  // the dip falls from ~69.6 to ~65.7 deg (beyond 3 deg). The object also swings the heading by
  // ~5 deg, which the turn gate sees first; the dip is judged once the apparent rotation is over
  // (the filters' delay, 0.2 s, and the rates' windows emptying of the ~5 deg step). The heading
  // is invalid throughout.
  const DisturbanceRun d = run_with_disturbance("50,0,0");
  EXPECT_EQ(d.flagged_before, 0);
  EXPECT_GE(d.first_flag_s, 20.0);
  EXPECT_LT(d.first_flag_s, 20.0 + 2.0);  // measured 1.8 s: until the heading-rate window has emptied
  EXPECT_EQ(d.valid_after, 0);
}

TEST(GeomagneticEndToEnd, ASmallFieldWithinTheTolerancesIsNotADisturbance) {
  const DisturbanceRun d = run_with_disturbance("5,5,5");
  EXPECT_EQ(d.flagged_before, 0);
  EXPECT_LT(d.first_flag_s, 0.0);
}

TEST(GeomagneticEndToEnd, ASoftIronChangeAfterCalibrationIsFlaggedAsADisturbance) {
  TempDir dir;
  std::ofstream(dir.file("soft.toml")) << "[sim]\nsoft_iron = [1.12, 0.0, 0.0, 0.0, 1.12, 0.0, 0.0, 0.0, 1.12]\n";
  const std::string where = place_args(45.4, -75.7, 2026.5);
  const std::string calibration = calibrate_at(dir, where);  // made before the soft iron changed
  const FlightRecord r = simulate_and_replay(
      dir, "--profile static --heading-deg 30 --duration 5 --rate 100 --config " + dir.file("soft.toml") + " " + where,
      where + " --calibration " + calibration);
  int flagged = 0;
  for (const Row& s : r.solution) flagged += (flags(s) & kMagDisturbance) ? 1 : 0;
  EXPECT_EQ(flagged, static_cast<int>(r.solution.size()));
}

TEST(GeomagneticEndToEnd, ReplayPositionOptionsOverrideTheConfig) {
  TempDir dir;
  std::ofstream(dir.file("ottawa.toml")) << "[position]\nsource = \"config\"\nlat_deg = 45.4\nlon_deg = -75.7\n"
                                            "decimal_year = 2026.5\n";
  const std::string where = place_args(-43.5, 172.6, 2026.5);
  const FlightRecord by_config = simulate_and_replay(dir, "--profile static --duration 3 " + where, "--config " + dir.file("ottawa.toml"));
  EXPECT_NEAR(by_config.solution.back().at("declination_deg"), -12.6, 0.3);
  TempDir dir2;
  const FlightRecord overridden =
      simulate_and_replay(dir2, "--profile static --duration 3 " + where, "--config " + dir.file("ottawa.toml") + " " + where);
  EXPECT_NEAR(overridden.solution.back().at("declination_deg"), 24.6, 0.3);
}

TEST(GeomagneticEndToEnd, WithoutAPositionTheSolutionHasNoTrueHeading) {
  TempDir dir;
  const FlightRecord r = simulate_and_replay(dir, "--profile static --duration 5", "");
  ASSERT_FALSE(r.solution.empty());
  EXPECT_TRUE(flags(r.solution.back()) & kNoPosition);
  EXPECT_FALSE(flags(r.solution.back()) & kMagDisturbance);
  EXPECT_EQ(r.solution.back().at("heading_true_valid"), 0.0);
  EXPECT_EQ(r.solution.back().at("heading_valid"), 1.0);
  EXPECT_EQ(r.solution.back().at("declination_deg"), 0.0);
}

TEST(GeomagneticEndToEnd, ReplayOutsideTheModelsWindowFlagsModelExpired) {
  TempDir dir;
  const FlightRecord r = simulate_and_replay(dir, "--profile static --duration 3 " + place_args(45.4, -75.7, 2031.0),
                                             place_args(45.4, -75.7, 2031.0));
  ASSERT_FALSE(r.solution.empty());
  EXPECT_TRUE(flags(r.solution.back()) & kModelExpired);
  EXPECT_EQ(r.solution.back().at("heading_true_valid"), 1.0);
}

TEST(GeomagneticEndToEnd, DeclinationCommandPrintsTheModelsFieldAndValidity) {
  std::string out;
  ASSERT_EQ(run_strapdown("declination --lat -80 --lon 240 --year 2025.0", &out), 0) << out;
  for (const char* word : {"wmm2025", "2025.0 to 2030.0", "within", "declination_deg  68.77", "inclination_deg  -72.00",
                           "H_nT             16898.1", "F_nT             54698.2", "X_nT             6117.5",
                           "Y_nT             15751.9", "Z_nT             -52022.5"}) {
    EXPECT_NE(out.find(word), std::string::npos) << word << " in\n" << out;
  }
}

TEST(GeomagneticEndToEnd, DeclinationCommandJsonGivesEveryValue) {
  std::string out;
  ASSERT_EQ(run_strapdown("declination --lat 0 --lon 120 --alt-km 100 --year 2027.5 --json", &out), 0) << out;
  EXPECT_NEAR(json_number(out, "declination_deg"), -0.23, 0.01) << out;
  EXPECT_NEAR(json_number(out, "inclination_deg"), -14.81, 0.01);
  EXPECT_NEAR(json_number(out, "X_nT"), 37711.5, 1.0);
  EXPECT_NEAR(json_number(out, "Y_nT"), -148.7, 1.0);
  EXPECT_NEAR(json_number(out, "Z_nT"), -9969.8, 1.0);
  EXPECT_NEAR(json_number(out, "H_nT"), 37711.8, 1.0);
  EXPECT_NEAR(json_number(out, "F_nT"), 39007.4, 1.0);
  EXPECT_NE(out.find("\"model\": \"wmm2025\""), std::string::npos);
  EXPECT_NE(out.find("\"within_validity\": true"), std::string::npos);
}

TEST(GeomagneticEndToEnd, DeclinationOutsideTheWindowStillAnswersAndSaysExpired) {
  std::string out;
  ASSERT_EQ(run_strapdown("declination --lat 45 --lon 10 --year 2032 --json", &out), 0) << out;
  EXPECT_NE(out.find("\"model_expired\": true"), std::string::npos) << out;
  EXPECT_NE(out.find("outside wmm2025's validity window"), std::string::npos) << out;
  EXPECT_TRUE(std::isfinite(json_number(out, "declination_deg")));
}

TEST(GeomagneticEndToEnd, AMissingModelIsAClearErrorWithExitTwo) {
  std::string out;
  EXPECT_EQ(run_strapdown("declination --lat 45 --lon 10 --model igrf99", &out), 2);
  EXPECT_NE(out.find("geomagnetic model 'igrf99' not found"), std::string::npos) << out;
  EXPECT_NE(out.find("GEOGRAPHICLIB_MAGNETIC_PATH"), std::string::npos) << out;
  EXPECT_EQ(run_strapdown("declination --lat 45 --lon 10 --model-path /nonexistent", &out), 2);

  TempDir dir;
  std::ofstream(dir.file("igrf.toml")) << "[geomagnetic]\nmodel_name = \"igrf99\"\n";
  ASSERT_EQ(run_strapdown("simulate --profile static --duration 1 --output " + dir.file("s.csv"), &out), 0) << out;
  EXPECT_EQ(run_strapdown("replay --input " + dir.file("s.csv") + " --output " + dir.file("o.csv") + " --config " +
                              dir.file("igrf.toml"),
                          &out),
            2);
  EXPECT_NE(out.find("strapdown replay: geomagnetic model 'igrf99' not found"), std::string::npos) << out;
}

TEST(GeomagneticEndToEnd, LatitudeWithoutLongitudeIsBadInput) {
  TempDir dir;
  std::string out;
  EXPECT_EQ(run_strapdown("simulate --profile static --duration 1 --lat 45 --output " + dir.file("s.csv"), &out), 2) << out;
  EXPECT_EQ(run_strapdown("declination --lat 95 --lon 0", &out), 2) << out;
}
