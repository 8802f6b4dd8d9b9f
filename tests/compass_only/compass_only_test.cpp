// Compass-only mode (no gyro) on simulated flights, through the real binary (simulate -> replay):
// the validity claims of issue 10 (compass-only targets) and issue 14 item 1. Each test prints
// the figures it measures; docs/performance.md and the README quote them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <random>

#include "interfaces/flags.hpp"
#include "interfaces/frames.hpp"
#include "tests/support/csv_table.hpp"

using namespace strapdown::testing;
using strapdown::wrap_180;
using strapdown::wrap_360;

namespace {

constexpr double kHold_s = 2.0;  // monitor.hold_time_s default
constexpr double kG = 9.80665;

bool heading_valid(const Row& s) { return s.at("heading_valid") != 0; }
bool attitude_valid(const Row& s) { return s.at("attitude_valid") != 0; }
double heading_error(const Row& s, const Row& t) { return std::abs(wrap_180(s.at("heading_mag_deg") - t.at("heading_mag_deg"))); }

struct Validity {
  double first_valid_s = -1;   // first sample with heading and attitude valid
  double valid_pct = 0;        // of the samples from then on: heading valid
  double attitude_valid_pct = 0;
  double worst_error_deg = 0;  // heading, over valid samples
  double rms_error_deg = 0;
};

Validity validity(const FlightRecord& r) {
  Validity v;
  std::size_t after = 0, valid = 0, att = 0;
  double sum_sq = 0;
  for (std::size_t i = 0; i < r.solution.size(); ++i) {
    const Row& s = r.solution[i];
    if (v.first_valid_s < 0 && heading_valid(s) && attitude_valid(s)) v.first_valid_s = s.at("time_s");
    if (v.first_valid_s < 0) continue;
    ++after;
    if (attitude_valid(s)) ++att;
    if (!heading_valid(s)) continue;
    ++valid;
    const double e = heading_error(s, r.truth[i]);
    v.worst_error_deg = std::max(v.worst_error_deg, e);
    sum_sq += e * e;
  }
  v.valid_pct = after ? 100.0 * static_cast<double>(valid) / static_cast<double>(after) : 0.0;
  v.attitude_valid_pct = after ? 100.0 * static_cast<double>(att) / static_cast<double>(after) : 0.0;
  v.rms_error_deg = valid ? std::sqrt(sum_sq / static_cast<double>(valid)) : 0.0;
  return v;
}

std::string write(const TempDir& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir.file(name)) << text;
  return dir.file(name);
}

}  // namespace

// Table 1 sensors, 60 s straight and level, dips 0-75 deg in both hemispheres. The old
// two-point rate had 0.66 deg/s of noise at dip 64 and kept the heading valid 4 % of the time.
TEST(CompassOnly, StraightAndLevelWithTable1SensorsIsValidAtEveryDipInBothHemispheres) {
  std::printf("%6s %10s %10s %10s %10s\n", "dip", "first s", "valid %", "att %", "worst deg");
  for (double dip : {0.0, 30.0, 50.0, 64.0, 70.0, 75.0, -30.0, -64.0, -75.0}) {
    TempDir dir;
    char args[256];
    std::snprintf(args, sizeof args,
                  "--profile cruise --gust-g 0 --speed-change-kt 0 --heading-deg 23 --duration 60 --rate 100 "
                  "--dip-deg %.0f --field-G 0.5",
                  dip);
    const Validity v = validity(simulate_and_replay(dir, args));
    std::printf("%6.0f %10.2f %10.2f %10.2f %10.3f\n", dip, v.first_valid_s, v.valid_pct, v.attitude_valid_pct,
                v.worst_error_deg);
    EXPECT_GT(v.first_valid_s, 0.0) << dip;
    EXPECT_LT(v.first_valid_s, kHold_s + 1.5) << dip;
    EXPECT_GE(v.valid_pct, 98.0) << dip;
    EXPECT_GE(v.attitude_valid_pct, 98.0) << dip;
    EXPECT_LT(v.worst_error_deg, 1.0) << dip;
  }
}

namespace {
// A 360 deg standard-rate turn at speed_kt: compass-only heading and attitude must be invalid
// from early in the roll-in until the hold after the roll-out; nothing valid is far off.
void check_full_turn(double speed_kt, double dip_deg, double heading_deg) {
  const double rate = 3.0, roll_rate = 5.0, straight_s = 20.0;
  const double v = speed_kt * 0.514444;
  const double bank_deg = std::atan(v * rate * M_PI / 180.0 / kG) * 180.0 / M_PI;
  const double roll_s = bank_deg / roll_rate;
  const double a = roll_rate * M_PI / 180.0;
  const double heading_in_rolls = 2.0 * (kG / v) * (-std::log(std::cos(a * roll_s)) / a) * 180.0 / M_PI;
  const double turn_s = (360.0 - heading_in_rolls) / rate;
  const double roll_out_end = straight_s + 2 * roll_s + turn_s;
  TempDir dir;
  char args[320];
  std::snprintf(args, sizeof args,
                "--profile turn --speed-kt %.0f --turn-rate-deg-s %.1f --roll-rate-deg-s %.1f --straight-s %.0f "
                "--turn-s %.4f --duration %.1f --rate 100 --dip-deg %.0f --heading-deg %.0f",
                speed_kt, rate, roll_rate, straight_s, turn_s, roll_out_end + 15.0, dip_deg, heading_deg);
  const FlightRecord r = simulate_and_replay(dir, args);
  double first_invalid = -1, bank_at_first_invalid = 0, first_valid_after = -1;
  double worst_roll_valid = 0, worst_heading_valid = 0;
  int valid_in_turn = 0, invalid_straight = 0, invalid_after_recovery = 0;
  for (std::size_t i = 0; i < r.solution.size(); ++i) {
    const Row& s = r.solution[i];
    const Row& t = r.truth[i];
    const double time = s.at("time_s");
    const bool hv = heading_valid(s), av = attitude_valid(s);
    if (time > kHold_s + 1.0 && time < straight_s && !(hv && av)) ++invalid_straight;
    if (time >= straight_s && first_invalid < 0 && !hv && !av) {
      first_invalid = time;
      bank_at_first_invalid = std::abs(t.at("roll_deg"));
    }
    if (first_invalid > 0 && time <= roll_out_end && (hv || av)) ++valid_in_turn;
    if (time > roll_out_end && hv && av && first_valid_after < 0) first_valid_after = time;
    if (first_valid_after > 0 && !(hv && av)) ++invalid_after_recovery;
    if (av) worst_roll_valid = std::max(worst_roll_valid, std::abs(wrap_180(s.at("roll_deg") - t.at("roll_deg"))));
    if (hv) worst_heading_valid = std::max(worst_heading_valid, heading_error(s, t));
  }
  const double heading_change = wrap_360(r.truth.back().at("heading_mag_deg") - r.truth.front().at("heading_mag_deg"));
  std::printf("%4.0f kt dip %3.0f hdg %3.0f: bank %4.1f, turned %5.1f deg; invalid %.2f s into the roll-in (bank %.1f); "
              "valid again %.2f s after roll-out; worst on valid: roll %.2f, heading %.2f deg\n",
              speed_kt, dip_deg, heading_deg, bank_deg, heading_change, first_invalid - straight_s, bank_at_first_invalid,
              first_valid_after - roll_out_end, worst_roll_valid, worst_heading_valid);
  EXPECT_LT(std::abs(wrap_180(heading_change)), 0.5);  // the profile really turned 360 deg
  EXPECT_EQ(invalid_straight, 0);
  ASSERT_GT(first_invalid, 0);
  EXPECT_LT(bank_at_first_invalid, 3.0);  // flagged within the first 3 deg of bank
  EXPECT_EQ(valid_in_turn, 0) << "heading or attitude valid between roll-in and roll-out end";
  ASSERT_GT(first_valid_after, 0);
  EXPECT_GE(first_valid_after - roll_out_end, kHold_s);  // the hold comes after the roll-out
  EXPECT_LE(first_valid_after - roll_out_end, kHold_s + 2.0);
  EXPECT_EQ(invalid_after_recovery, 0);
  EXPECT_LT(worst_roll_valid, 3.0);  // the bank reached before the flag, nothing more
}
}  // namespace

TEST(CompassOnly, StandardRateTurnsFrom60To160KtMakeHeadingAndAttitudeInvalidFromRollInUntilAfterRollOut) {
  for (double kt : {60.0, 100.0, 130.0, 160.0}) check_full_turn(kt, 60.0, 0.0);
}

TEST(CompassOnly, StandardRateTurnsAreFlaggedAtHighDipsBothHemispheresAndEveryStartHeading) {
  for (const auto& [dip, heading] : {std::pair{75.0, 90.0}, {-64.0, 180.0}, {20.0, 270.0}, {-75.0, 45.0}}) {
    check_full_turn(100.0, dip, heading);
  }
}

// A two-blade propeller at 2400 rpm: +/-0.3 g at 40 and 80 Hz (aliased at 100 Hz), straight and
// level; alone, and with the cruise profile's light chop (--gust-g 0.02: vertical gusts to
// +/-0.04 g, the aircraft rocking +/-2 deg in pitch and 3 deg in roll, which the accelerometer
// follows). The chop's crests pass the 0.03 g threshold; its mean and rms over the window do not.
TEST(CompassOnly, EngineVibrationAloneOrWithLightChopKeepsTheHeadingValidAndRight) {
  for (double gust_g : {0.0, 0.02}) {
    for (double dip : {60.0, 70.0}) {
      TempDir dir;
      const std::string cfg = write(dir, "vib.toml", "[sim]\nvibration_g = 0.3\n");
      char args[320];
      std::snprintf(args, sizeof args,
                    "--profile cruise --gust-g %.2f --speed-change-kt 0 --heading-deg 40 --duration 60 --rate 100 "
                    "--dip-deg %.0f --config %s",
                    gust_g, dip, cfg.c_str());
      const Validity v = validity(simulate_and_replay(dir, args));
      std::printf("vibration 0.3 g, chop %.2f g, dip %.0f: valid %.1f %% (attitude %.1f %%), worst error %.2f deg, "
                  "rms %.2f\n", gust_g, dip, v.valid_pct, v.attitude_valid_pct, v.worst_error_deg, v.rms_error_deg);
      EXPECT_GE(v.valid_pct, 90.0);
      EXPECT_LE(v.worst_error_deg, 1.0);
    }
  }
}

// Light turbulence as the simulator models it (--turbulence light: vertical gusts 0.05 g rms and
// attitude upsets of 1 deg rms in roll with the banked lift's sideways pull, 0.5 deg in pitch):
// the accelerometer reads wings level through an upset, and without a gyro nothing can tell a
// slow upset from a heading change -- the heading is 1-2.6 deg off. So rough air must keep it
// invalid: no valid sample more than 1 deg wrong (a gate on the mean load factor alone let 17 %
// through, 2.2 deg off).
TEST(CompassOnly, LightTurbulenceWithAttitudeUpsetsIsNotPublishedAsValidAndWrong) {
  for (const auto& [dip, heading] : {std::pair{60.0, 40.0}, {-70.0, 130.0}}) {
    TempDir dir;
    const std::string cfg = write(dir, "vib.toml", "[sim]\nvibration_g = 0.3\n");
    char args[320];
    std::snprintf(args, sizeof args,
                  "--profile cruise --gust-g 0 --turbulence light --speed-change-kt 0 --heading-deg %.0f --duration 60 "
                  "--rate 100 --dip-deg %.0f --config %s",
                  heading, dip, cfg.c_str());
    const Validity v = validity(simulate_and_replay(dir, args));
    std::printf("light turbulence, dip %.0f: valid %.1f %% (attitude %.1f %%), worst error on valid %.2f deg\n", dip,
                v.valid_pct, v.attitude_valid_pct, v.worst_error_deg);
    EXPECT_LE(v.worst_error_deg, 1.0);
  }
}

TEST(CompassOnly, WithoutTheLowPassEngineVibrationWouldCorruptTheHeading) {
  // The same flight per sample (filter_tau_s = 0): the control that shows the filter is what helps.
  TempDir dir;
  const std::string cfg = write(dir, "vib.toml", "[sim]\nvibration_g = 0.3\n");
  const std::string raw = write(dir, "raw.toml", "[attitude]\nfilter_tau_s = 0\n");
  const FlightRecord r = simulate_and_replay(
      dir, "--profile cruise --gust-g 0 --speed-change-kt 0 --heading-deg 40 --duration 20 --rate 100 --config " + cfg,
      "--config " + raw);
  const Validity v = validity(r);
  std::printf("vibration per sample: valid %.1f %%\n", v.valid_pct);
  EXPECT_LT(v.valid_pct, 50.0);
}

namespace {
// MEMS-grade sensors: mag noise per axis, accelerometer noise, hard iron; calibrated with the
// node's own ellipsoid fit from a simulated tumble, then left at rest.
void check_mems_at_rest(double noise_mG, double rate_Hz, double dip_deg) {
  TempDir dir;
  char sim[256];
  std::snprintf(sim, sizeof sim, "[sim]\nmag_noise_G = %.6f\nacc_noise_g = 0.002\nhard_iron_G = [0.12, -0.08, 0.05]\n",
                noise_mG * 1e-3);
  const std::string cfg = write(dir, "mems.toml", sim);
  char common[200];
  std::snprintf(common, sizeof common, "--rate %.1f --dip-deg %.0f --field-G 0.5 --config %s", rate_Hz, dip_deg,
                cfg.c_str());
  std::string out;
  ASSERT_EQ(run_strapdown("simulate --profile tumble --duration 120 " + std::string(common) + " --output " +
                              dir.file("tumble.csv"), &out), 0) << out;
  ASSERT_EQ(run_strapdown("calibrate --input " + dir.file("tumble.csv") + " --output " + dir.file("cal.bin") +
                              " --method ellipsoid --expected-field-G 0.5", &out), 0) << out;
  const FlightRecord r = simulate_and_replay(
      dir, "--profile static --heading-deg 137 --duration 30 " + std::string(common), "--calibration " + dir.file("cal.bin"));
  const Validity v = validity(r);
  std::printf("MEMS %.0f mG at %.1f Hz, dip %.0f: valid from %.2f s, then %.1f %%; rms error %.2f deg\n", noise_mG,
              rate_Hz, dip_deg, v.first_valid_s, v.valid_pct, v.rms_error_deg);
  EXPECT_GT(v.first_valid_s, kHold_s);        // never before the hold
  EXPECT_LE(v.first_valid_s, kHold_s + 1.0);  // the target: within hold + 1 s
  EXPECT_GE(v.valid_pct, 99.0);
  EXPECT_LE(v.rms_error_deg, 1.5);
}
}  // namespace

TEST(CompassOnly, MemsGradeSensorsAtRestAfterCalibrationAreValidWithinHoldPlusOneSecond) {
  check_mems_at_rest(5.0, 100.0, 60.0);
  check_mems_at_rest(7.0, 285.7, 60.0);
  check_mems_at_rest(8.0, 400.0, 64.0);
}

// ---- Any input rate (issue 10 item 4, issue 14 item 1): hand-written recordings ----

namespace {
// A level body in a 0.5 G / 60 deg field at heading h(t), one row per time stamp.
void write_level_recording(const std::string& path, const std::vector<double>& times_s,
                           const std::function<double(double)>& heading_deg) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fputs("time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C\n", f);
  const double h_G = 0.25, z_G = 0.5 * std::sin(60.0 * M_PI / 180.0);
  // A little noise (0.1 mG, 0.1 mg) so no channel repeats and trips the stuck detector.
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1e-4);
  for (double t : times_s) {
    const double psi = heading_deg(t) * M_PI / 180.0;
    std::fprintf(f, "%.9f,%.9f,%.9f,%.9f,%.6f,%.6f,%.6f,20\n", t, h_G * std::cos(psi) + n(rng), -h_G * std::sin(psi) + n(rng),
                 z_G + n(rng), n(rng), n(rng), -1.0 + n(rng));
  }
  std::fclose(f);
}

std::vector<Row> replay(const TempDir& dir, const std::string& input, int* exit_code = nullptr, std::string* out = nullptr) {
  std::string text;
  const int code = run_strapdown("replay --input " + input + " --output " + dir.file("solution.csv"), &text);
  if (exit_code) *exit_code = code;
  if (out) *out = text;
  return code == 0 ? read_csv(dir.file("solution.csv")) : std::vector<Row>{};
}
}  // namespace

TEST(CompassOnly, AtTenKilohertzATwoDegreePerSecondTurnIsMeasuredAndFlagged) {
  // The old 1024-entry history spanned 0.1 s at 10 kHz: "no rate yet" read as 0 deg/s, valid.
  TempDir dir;
  std::vector<double> t;
  for (int i = 0; i < 100000; ++i) t.push_back(i * 1e-4);  // 10 s at 10 kHz
  write_level_recording(dir.file("fast.csv"), t, [](double s) { return s < 5.0 ? 10.0 : 10.0 + 2.0 * (s - 5.0); });
  const std::vector<Row> rows = replay(dir, dir.file("fast.csv"));
  ASSERT_EQ(rows.size(), t.size());
  int valid_turning = 0, rate_off = 0, turning = 0;
  bool valid_before = false;
  for (const Row& s : rows) {
    const double time = s.at("time_s");
    if (time > 4.0 && time < 5.0 && heading_valid(s)) valid_before = true;
    if (time > 6.5) {
      ++turning;
      if (heading_valid(s) || attitude_valid(s)) ++valid_turning;
    }
    if (time > 8.0 && std::abs(s.at("heading_rate_deg_s") - 2.0) > 0.1) ++rate_off;
  }
  EXPECT_TRUE(valid_before);
  EXPECT_EQ(valid_turning, 0);
  EXPECT_GT(turning, 0);
  EXPECT_EQ(rate_off, 0);  // 2 deg/s measured, not 0
}

TEST(CompassOnly, AfterAMillionSecondGapTheHeadingGoesThroughItsHoldAgain) {
  TempDir dir;
  std::vector<double> t;
  for (int i = 0; i < 1000; ++i) t.push_back(i * 0.01);
  for (int i = 0; i < 1000; ++i) t.push_back(1e6 + i * 0.01);
  write_level_recording(dir.file("gap.csv"), t, [](double) { return 200.0; });
  const std::vector<Row> rows = replay(dir, dir.file("gap.csv"));
  ASSERT_EQ(rows.size(), t.size());
  ASSERT_TRUE(heading_valid(rows[999]));
  double first_valid_after_gap = -1;
  for (std::size_t i = 1000; i < rows.size(); ++i) {
    if (heading_valid(rows[i]) && first_valid_after_gap < 0) first_valid_after_gap = rows[i].at("time_s") - 1e6;
  }
  std::printf("valid again %.2f s after the gap\n", first_valid_after_gap);
  EXPECT_FALSE(heading_valid(rows[1000]));
  EXPECT_FALSE(attitude_valid(rows[1000]));
  EXPECT_GE(first_valid_after_gap, kHold_s);
  EXPECT_LE(first_valid_after_gap, kHold_s + 1.0);
}

TEST(CompassOnly, ReplayTakesTheRateFromTheTimeStampsFrom10To1000HzWithJitter) {
  std::printf("%8s %10s %10s\n", "rate Hz", "first s", "valid %");
  for (double rate : {10.0, 25.0, 100.0, 285.7, 1000.0}) {
    TempDir dir;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> jitter(-0.3, 0.3);
    std::vector<double> t;
    for (double now = 0; now < 30.0; now += (1.0 + jitter(rng)) / rate) t.push_back(now);
    // A 20 s straight leg, then a 2 deg/s turn: quiet must be valid, turning must not be.
    write_level_recording(dir.file("jitter.csv"), t, [](double s) { return s < 20.0 ? 100.0 : 100.0 + 2.0 * (s - 20.0); });
    const std::vector<Row> rows = replay(dir, dir.file("jitter.csv"));
    ASSERT_EQ(rows.size(), t.size()) << rate;
    double first = -1;
    int straight = 0, straight_valid = 0, valid_turning = 0;
    for (const Row& s : rows) {
      const double time = s.at("time_s");
      if (first < 0 && heading_valid(s)) first = time;
      if (first > 0 && time < 20.0) {
        ++straight;
        straight_valid += heading_valid(s) ? 1 : 0;
      }
      if (time > 21.5 && (heading_valid(s) || attitude_valid(s))) ++valid_turning;
    }
    const double pct = 100.0 * straight_valid / std::max(1, straight);
    std::printf("%8.1f %10.2f %10.2f\n", rate, first, pct);
    EXPECT_GE(first, kHold_s) << rate;
    EXPECT_LE(first, kHold_s + 1.0) << rate;
    EXPECT_EQ(pct, 100.0) << rate;
    EXPECT_EQ(valid_turning, 0) << rate;
  }
}

TEST(CompassOnly, AConfigTheInputsRateCannotHonourIsAnErrorNamingTheKey) {
  TempDir dir;
  std::vector<double> t;
  for (int i = 0; i < 100; ++i) t.push_back(i * 0.1);  // 10 Hz
  write_level_recording(dir.file("slow.csv"), t, [](double) { return 0.0; });
  std::ofstream(dir.file("short.toml")) << "[attitude]\nheading_rate_window_s = 0.26\n";
  std::string out;
  const int code = run_strapdown("replay --input " + dir.file("slow.csv") + " --output " + dir.file("o.csv") + " --config " +
                                     dir.file("short.toml"), &out);
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("attitude.heading_rate_window_s"), std::string::npos) << out;
  EXPECT_NE(out.find("10 Hz"), std::string::npos) << out;
}
