// simulate -> replay through the real binary: the accuracy and validity claims of the README.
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

struct Errors {
  double heading_max = 0, pitch_max = 0, roll_max = 0, heading_rms = 0;
};

Errors errors(const FlightRecord& r) {
  Errors e;
  double sum = 0;
  for (std::size_t i = 0; i < r.solution.size(); ++i) {
    const Row& s = r.solution[i];
    const Row& t = r.truth[i];
    const double dh = std::abs(wrap_180(s.at("heading_mag_deg") - t.at("heading_mag_deg")));
    e.heading_max = std::max(e.heading_max, dh);
    e.pitch_max = std::max(e.pitch_max, std::abs(s.at("pitch_deg") - t.at("pitch_deg")));
    e.roll_max = std::max(e.roll_max, std::abs(wrap_180(s.at("roll_deg") - t.at("roll_deg"))));
    sum += dh * dh;
  }
  e.heading_rms = std::sqrt(sum / static_cast<double>(r.solution.size()));
  return e;
}

// The maths tests compare every sample of a sweep with the truth: per sample, no low-pass (whose
// 0.2 s delay is an error against the truth while the body rotates, and is gated in flight).
std::string per_sample_args(const TempDir& dir) {
  std::ofstream(dir.file("per_sample.toml")) << "[attitude]\nfilter_tau_s = 0.0\n";
  return "--config " + dir.file("per_sample.toml");
}

}  // namespace

TEST(EndToEnd, NoiseFreeTiltSweepToSixtyDegreesIsExactToAHundredthOfADegree) {
  TempDir dir;
  const FlightRecord r = simulate_and_replay(dir, "--profile tilt-sweep --tilt-limit-deg 60 --duration 120 --rate 100 --sensor-errors none",
                                             per_sample_args(dir));
  ASSERT_EQ(r.solution.size(), 12000u);
  const Errors e = errors(r);
  std::printf("noise-free tilt sweep +/-60: max heading %.2e deg, pitch %.2e, roll %.2e\n", e.heading_max, e.pitch_max, e.roll_max);
  EXPECT_LT(e.heading_max, 0.01);
  EXPECT_LT(e.pitch_max, 0.01);
  EXPECT_LT(e.roll_max, 0.01);
}

// With the Table 1 sensor errors the per-sample solution can be no better than the sensors allow:
// sigma_heading^2 ~ (sigma_field / H)^2 + (sigma_tilt * tan(dip))^2. The bound is that prediction
// with every term taken at its largest (a 0.55 mG field error, the accelerometer's tilt noise);
// the test fails if the pipeline adds error of its own (misaligned samples, a wrong sign).
TEST(EndToEnd, Table1NoiseHeadingErrorIsWhatTheSensorsAllowAtEveryDip) {
  std::printf("%8s %10s %12s %12s\n", "dip", "H mG", "rms deg", "bound deg");
  for (double dip : {10.0, 40.0, 60.0, 75.0, -40.0, -75.0}) {
    TempDir dir;
    char args[256];
    std::snprintf(args, sizeof args,
                  "--profile tilt-sweep --tilt-limit-deg 45 --duration 60 --rate 100 --dip-deg %.1f --field-G 0.5", dip);
    const FlightRecord r = simulate_and_replay(dir, args, per_sample_args(dir));
    const Errors e = errors(r);
    const double h_G = 0.5 * std::cos(dip * M_PI / 180.0);
    const double field_term = 0.55e-3 / h_G;                          // rad
    const double tilt_term = 0.0005 * std::abs(std::tan(dip * M_PI / 180.0));  // 0.5 mg noise -> rad
    const double bound_deg = 1.5 * std::hypot(field_term, tilt_term) * 180.0 / M_PI;
    std::printf("%8.1f %10.1f %12.4f %12.4f\n", dip, h_G * 1e3, e.heading_rms, bound_deg);
    EXPECT_LT(e.heading_rms, bound_deg) << "dip " << dip;
    EXPECT_LT(e.pitch_max, 0.2);
    EXPECT_LT(e.roll_max, 0.2);
  }
}

// Set/reset every 10th frame (the frames between: one conversion minus the last cycle's offset)
// against every frame, with Table 1 noise while the head warms up at 0.1 degC/s (its bridge
// offset drifts with it, 2.4 mG of fake field over the minute). Per sample on a tilt sweep (no
// low-pass) both stay within the bound of the test above; a frame between cycles is one
// conversion where a cycle averages two, so its noise and 12-bit quantization are up to sqrt(2)
// larger there (measured: 0.125 -> 0.156 deg rms). With the node's default low-pass, held still,
// the difference is within 15 % (measured 0.091 vs 0.099 deg rms).
namespace {
double heading_rms_deg(int cycle_every_frames, const std::string& profile_args, bool per_sample) {
  TempDir dir;
  const std::string config = dir.file("c.toml");
  std::ofstream(config) << "[attitude]\nfilter_tau_s = " << (per_sample ? "0.0" : "0.1")
                        << "\n[sim]\ntemp_start_C = 0.0\ntemp_rate_C_per_s = 0.1\n"
                        << "[set_reset]\ncycle_every_frames = " << cycle_every_frames << "\n";
  const FlightRecord r = simulate_and_replay(dir, profile_args + " --config " + config, "--config " + config);
  EXPECT_EQ(r.solution.size(), 6000u);
  return errors(r).heading_rms;
}
}  // namespace

TEST(EndToEnd, SetResetEveryTenthFrameKeepsTheHeadingWithinTheSameBoundWhileTheOffsetDrifts) {
  const double dip = 60.0;
  const double h_G = 0.5 * std::cos(dip * M_PI / 180.0);
  const double bound_deg = 1.5 * std::hypot(0.55e-3 / h_G, 0.0005 * std::tan(dip * M_PI / 180.0)) * 180.0 / M_PI;
  const std::string sweep = "--profile tilt-sweep --tilt-limit-deg 45 --duration 60 --rate 100 --dip-deg 60 --field-G 0.5";
  const double sweep_1 = heading_rms_deg(1, sweep, true), sweep_10 = heading_rms_deg(10, sweep, true);
  const std::string still =
      "--profile static --heading-deg 123 --pitch-deg 8 --roll-deg -12 --duration 60 --rate 100 --dip-deg 60 --field-G 0.5";
  const double still_1 = heading_rms_deg(1, still, false), still_10 = heading_rms_deg(10, still, false);
  std::printf("heading rms, set/reset every frame vs every 10th: tilt sweep per sample %.4f vs %.4f deg (bound %.4f); "
              "held still, default low-pass %.4f vs %.4f deg\n",
              sweep_1, sweep_10, bound_deg, still_1, still_10);
  EXPECT_LT(sweep_1, bound_deg);
  EXPECT_LT(sweep_10, bound_deg);
  EXPECT_LT(sweep_10, std::sqrt(2.0) * sweep_1);
  EXPECT_LT(still_1, bound_deg);
  EXPECT_LT(still_10, bound_deg);
  EXPECT_LT(still_10, 1.15 * still_1);
}

namespace {

// The turn-profile claims: heading and (compass-only) attitude invalid from at most 1 s after
// the bank is established until the turn ends; valid again after the hold, once the rates'
// windows have emptied of the turn (hold + window 0.8 s + filter delay 0.2 s + 0.5 s);
// straight and level stays valid.
void check_turn(double speed_kt) {
  TempDir dir;
  const double straight_s = 20, turn_s = 40, roll_rate = 5, rate = 3;
  char args[256];
  std::snprintf(args, sizeof args,
                "--profile turn --speed-kt %.0f --turn-rate-deg-s %.1f --roll-rate-deg-s %.1f --straight-s %.0f "
                "--turn-s %.0f --duration 100 --rate 100",
                speed_kt, rate, roll_rate, straight_s, turn_s);
  const FlightRecord r = simulate_and_replay(dir, args);
  const double v = speed_kt * 0.514444;
  const double bank_deg = std::atan(v * rate * M_PI / 180.0 / 9.80665) * 180.0 / M_PI;
  const double roll_s = bank_deg / roll_rate;
  const double bank_established = straight_s + roll_s;
  const double roll_out_start = bank_established + turn_s;
  const double turn_end = roll_out_start + roll_s;
  const double hold_s = 2.0;
  double first_valid_after = -1;
  int invalid_in_straight = 0, valid_in_turn = 0, invalid_after_recovery = 0;
  for (const Row& s : r.solution) {
    const double t = s.at("time_s");
    const bool any_valid = s.at("heading_valid") != 0 || s.at("attitude_valid") != 0;
    const bool all_valid = s.at("heading_valid") != 0 && s.at("attitude_valid") != 0;
    if (t > hold_s + 1.0 && t < straight_s && !all_valid) ++invalid_in_straight;
    if (t >= bank_established + 1.0 && t <= turn_end && any_valid) ++valid_in_turn;
    if (t > turn_end && all_valid && first_valid_after < 0) first_valid_after = t;
    if (first_valid_after > 0 && t > first_valid_after && !all_valid) ++invalid_after_recovery;
  }
  std::printf("%.0f kt: bank %.1f deg; valid again %.2f s after rolling out\n", speed_kt, bank_deg, first_valid_after - turn_end);
  EXPECT_EQ(invalid_in_straight, 0) << speed_kt << " kt";
  EXPECT_EQ(valid_in_turn, 0) << speed_kt << " kt";
  ASSERT_GT(first_valid_after, 0) << speed_kt << " kt";
  EXPECT_GE(first_valid_after - turn_end, hold_s);
  EXPECT_LE(first_valid_after - turn_end, hold_s + 0.8 + 0.2 + 0.5);
  EXPECT_EQ(invalid_after_recovery, 0);
}

}  // namespace

TEST(EndToEnd, StandardRateTurnAt100KtIsFlaggedInvalidAndRecovers) { check_turn(100.0); }
TEST(EndToEnd, StandardRateTurnAt60KtIsFlaggedInvalidByTheTurnGateAlone) { check_turn(60.0); }

TEST(EndToEnd, StraightAndLevelUnacceleratedFlightStaysValid) {
  TempDir dir;
  const FlightRecord r = simulate_and_replay(dir, "--profile cruise --gust-g 0 --speed-change-kt 0 --duration 60 --rate 100 --heading-deg 237");
  int invalid = 0;
  for (const Row& s : r.solution) {
    if (s.at("time_s") > 2.9 && (s.at("heading_valid") == 0 || s.at("attitude_valid") == 0)) ++invalid;  // window + hold
  }
  EXPECT_EQ(invalid, 0);
}

TEST(EndToEnd, GustsAreFlaggedByTheAccelerationGate) {
  TempDir dir;
  const FlightRecord r = simulate_and_replay(dir, "--profile cruise --gust-g 0.2 --duration 60 --rate 100");
  int accel_gated = 0;
  for (const Row& s : r.solution) {
    if (static_cast<unsigned>(s.at("flags")) & strapdown::flag::kAccelGate) ++accel_gated;
  }
  EXPECT_GT(accel_gated, 100);
}
