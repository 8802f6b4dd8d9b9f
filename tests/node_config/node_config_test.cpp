#include "libraries/node_config/node_config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace strapdown;
using ::testing::HasSubstr;

namespace {
std::string all_errors(const ConfigResult& r) {
  std::string s;
  for (const auto& e : r.errors) s += e + "\n";
  return s;
}
// Budgets that add up to 945 us: what a 1 kHz node (1000 us frames) can be given.
constexpr const char* kBudgetsFor1kHz =
    "[budget]\nset_reset_sequencer_us = 300\nsensor_acquisition_us = 50\nattitude_heading_us = 50\n"
    "accel_monitor_us = 25\nahrs_us = 25\noutput_us = 150\ngeomagnetic_monitor_us = 100\n"
    "calibration_store_us = 20\nstatus_us = 25\ncan_node_services_us = 100\ncan_calibration_us = 50\n"
    "service_heartbeat_us = 50\n";
}  // namespace

TEST(NodeConfig, ShippedFileStatesExactlyTheBuiltInDefaults) {
  const ConfigResult r = load_config_file(STRAPDOWN_SOURCE_DIR "/config/strapdown.toml");
  ASSERT_TRUE(r.config.has_value()) << all_errors(r);
  EXPECT_TRUE(*r.config == NodeConfig{});
}

TEST(NodeConfig, EmptyTextGivesTheDefaults) {
  const ConfigResult r = parse_config("", "empty");
  ASSERT_TRUE(r.config.has_value());
  EXPECT_TRUE(*r.config == NodeConfig{});
}

TEST(NodeConfig, ValuesOverrideDefaults) {
  const ConfigResult r = parse_config("[frame]\nrate_Hz = 50\n[monitor]\nhold_time_s = 3.5\n", "t");
  ASSERT_TRUE(r.config.has_value()) << all_errors(r);
  EXPECT_DOUBLE_EQ(r.config->frame.rate_Hz, 50.0);
  EXPECT_DOUBLE_EQ(r.config->monitor.hold_time_s, 3.5);
}

TEST(NodeConfig, UnknownKeyIsAnErrorNamingIt) {
  const ConfigResult r = parse_config("[monitor]\nhold_tme_s = 2\n", "t");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("unknown key 'monitor.hold_tme_s'"));
}

TEST(NodeConfig, UnknownSectionIsAnErrorNamingIt) {
  const ConfigResult r = parse_config("[monitr]\nhold_time_s = 2\n", "t");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("unknown key 'monitr'"));
}

TEST(NodeConfig, WrongTypeIsAnErrorNamingTheKey) {
  const ConfigResult r = parse_config("[mag]\nadc_bits = \"twelve\"\n", "t");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("key 'mag.adc_bits' must be an integer"));
}

TEST(NodeConfig, FloatWhereAnIntegerIsNeededIsAnError) {
  const ConfigResult r = parse_config("[frame]\noutput_divisor = 2.5\n", "t");
  EXPECT_THAT(all_errors(r), HasSubstr("key 'frame.output_divisor' must be an integer"));
}

TEST(NodeConfig, OutOfRangeIsAnErrorNamingTheKeyAndTheRange) {
  const ConfigResult r = parse_config("[monitor]\naccel_threshold_g = -0.1\n", "t");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("key 'monitor.accel_threshold_g' = -0.1 is out of range"));
}

TEST(NodeConfig, TheBusBitRateAndShareAreClassicCanRatesAndAPercentage) {
  const ConfigResult ok = parse_config("[can]\nbitrate_bps = 125000\nmax_bus_share_pct = 0.5\n", "t");
  ASSERT_TRUE(ok.config.has_value()) << all_errors(ok);
  EXPECT_EQ(ok.config->can.bitrate_bps, 125000);
  EXPECT_DOUBLE_EQ(ok.config->can.max_bus_share_pct, 0.5);
  EXPECT_THAT(all_errors(parse_config("[can]\nbitrate_bps = 2000000\n", "t")),
              HasSubstr("key 'can.bitrate_bps' = 2e+06 is out of range"));
  EXPECT_THAT(all_errors(parse_config("[can]\nbitrate_bps = 500000.0\n", "t")),
              HasSubstr("key 'can.bitrate_bps' must be an integer"));
  EXPECT_THAT(all_errors(parse_config("[can]\nmax_bus_share_pct = 0\n", "t")),
              HasSubstr("key 'can.max_bus_share_pct' = 0 is out of range"));
  EXPECT_THAT(all_errors(parse_config("[can]\nmax_bus_share_pct = 101\n", "t")),
              HasSubstr("key 'can.max_bus_share_pct' = 101 is out of range"));
}

TEST(NodeConfig, BadChoiceListsTheAllowedValues) {
  const ConfigResult r = parse_config("[attitude]\ntilt_sensor = \"gyro\"\n", "t");
  EXPECT_THAT(all_errors(r), HasSubstr("key 'attitude.tilt_sensor' must be one of \"accelerometer\", \"two_axis\""));
}

TEST(NodeConfig, ArrayOfWrongLengthIsAnError) {
  const ConfigResult r = parse_config("[sim]\nhard_iron_G = [0.1, 0.2]\n", "t");
  EXPECT_THAT(all_errors(r), HasSubstr("key 'sim.hard_iron_G' must be an array of 3 numbers"));
}

TEST(NodeConfig, SyntaxErrorNamesTheLine) {
  const ConfigResult r = parse_config("[frame]\nrate_Hz = = 3\n", "bad.toml");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("bad.toml:2:"));
}

TEST(NodeConfig, SettleTimesThatDoNotFitInAFrameAreRejected) {
  const ConfigResult r = parse_config("[set_reset]\nset_settle_us = 4000\nreset_settle_us = 4000\n[frame]\nrate_Hz = 200\n", "t");
  EXPECT_THAT(all_errors(r), HasSubstr("set_reset.set_settle_us"));
}

TEST(NodeConfig, AnyRateWindowFitsAtAThousandHertzBecauseNothingIsBufferedBySamples) {
  // The old 1024-entry history refused (or silently shortened) a 2 s window at 1 kHz. (The
  // gentle-turn slope must be the longer window: 60 s here.)
  const ConfigResult r = parse_config(std::string("[frame]\nrate_Hz = 1000\n[attitude]\nheading_rate_window_s = 30\n"
                                                  "[monitor]\nsustained_turn_window_s = 60\n") +
                                          kBudgetsFor1kHz,
                                      "t");
  EXPECT_TRUE(r.config.has_value()) << all_errors(r);
}

TEST(NodeConfig, AGentleTurnWindowNoLongerThanTheHeadingRateWindowIsAnErrorNamingTheKey) {
  const ConfigResult r = parse_config("[attitude]\nheading_rate_window_s = 5\n[monitor]\nsustained_turn_window_s = 5\n", "t");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("monitor.sustained_turn_window_s"));
  const ConfigResult off = parse_config(
      "[attitude]\nheading_rate_window_s = 5\n[monitor]\nsustained_turn_window_s = 5\nsustained_turn_rate_deg_s = 0\n", "t");
  EXPECT_TRUE(off.config.has_value()) << all_errors(off);  // the gate off: nothing to compare
}

TEST(NodeConfig, AWindowHoldingTooFewSamplesAtTheFrameRateIsAnErrorNamingTheKey) {
  const ConfigResult r = parse_config("[frame]\nrate_Hz = 10\n[attitude]\nheading_rate_window_s = 0.2\n", "t");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("attitude.heading_rate_window_s"));
  EXPECT_THAT(all_errors(r), HasSubstr("10 Hz"));
}

TEST(NodeConfig, TheDefaultsCanBeHonouredAtEveryRateFrom10To1000HzAndAt10kHz) {
  for (double rate_Hz : {10.0, 25.0, 50.0, 100.0, 285.7, 400.0, 1000.0, 10000.0}) {
    EXPECT_TRUE(rate_errors(NodeConfig{}, rate_Hz).empty()) << rate_Hz;
  }
}

TEST(NodeConfig, BelowTheRateTheDefaultsCanHonourEachProblemNamesItsKey) {
  const std::vector<std::string> e = rate_errors(NodeConfig{}, 5.0);
  std::string all;
  for (const std::string& x : e) all += x + "\n";
  EXPECT_THAT(all, HasSubstr("attitude.dip_rate_window_s"));
  EXPECT_THAT(all, HasSubstr("attitude.max_sample_gap_s"));
  EXPECT_THAT(all, HasSubstr("5 Hz"));
}

TEST(NodeConfig, HoldOrWindowShorterThanTheFiltersDelayIsRejected) {
  const ConfigResult r = parse_config("[attitude]\nfilter_tau_s = 1.5\n", "t");
  EXPECT_THAT(all_errors(r), HasSubstr("monitor.hold_time_s"));
  EXPECT_THAT(all_errors(r), HasSubstr("attitude.dip_rate_window_s"));
}

TEST(NodeConfig, RateFromTimeStampsIsTheMedianIntervalDespiteJitterAndGaps) {
  std::vector<std::int64_t> t;
  std::int64_t now = 0;
  for (int i = 0; i < 1000; ++i) {
    now += (i % 2 == 0 ? 2'600'000 : 4'400'000);  // 285.7 Hz mean, +/-30 % jitter
    if (i == 500) now += 1'000'000'000'000'000LL;  // a 1e6 s gap
    t.push_back(now);
  }
  const double rate = rate_from_time_stamps_Hz(t);
  EXPECT_GT(rate, 1e9 / 4'400'000 - 1);
  EXPECT_LT(rate, 1e9 / 2'600'000 + 1);
  EXPECT_EQ(rate_from_time_stamps_Hz({5}), 0.0);
}

TEST(NodeConfig, MissingFileIsAnError) {
  const ConfigResult r = load_config_file("/nonexistent/strapdown.toml");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("cannot read config file"));
}

TEST(NodeConfig, DefaultMagneticScaleIsTheNotesTwelveBitsOver1600mG) {
  const NodeConfig c;
  // 1.6 G / 4096 counts = 0.39 mG per count
  EXPECT_NEAR(1e3 / mag_counts_per_gauss(c.mag), 0.390625, 1e-9);
}

TEST(NodeConfig, AFolderAsTheConfigIsRefusedByName) {
  const ConfigResult r = load_config_file(STRAPDOWN_SOURCE_DIR "/config");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("config file '" STRAPDOWN_SOURCE_DIR "/config' is a folder, not a file"));
}

TEST(NodeConfig, AnEndlessFileIsRefusedAfterTheSizeLimitNotReadForever) {
  const auto start = std::chrono::steady_clock::now();
  const ConfigResult r = load_config_file("/dev/zero");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("config file '/dev/zero' is larger than 1048576 bytes: not a config file"));
}

TEST(NodeConfig, AFileJustUnderTheSizeLimitIsStillRead) {
  const std::string path = std::filesystem::temp_directory_path() / ("strapdown-big-" + std::to_string(getpid()) + ".toml");
  {
    std::ofstream out(path);
    out << "[frame]\nrate_Hz = 50\n";
    out << std::string(kMaxConfigBytes - 64, '#') << "\n";  // one long comment
  }
  const ConfigResult r = load_config_file(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(r.config.has_value()) << all_errors(r);
  EXPECT_EQ(r.config->frame.rate_Hz, 50.0);
}

TEST(NodeConfig, MinimumFieldAboveTheMaximumIsRefusedNamingBothKeys) {
  const ConfigResult r = parse_config("[mag]\nmin_field_G = 0.8\nmax_field_G = 0.5\n", "t");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("key 'mag.min_field_G' = 0.8 must be below 'mag.max_field_G' = 0.5"));
  EXPECT_FALSE(parse_config("[mag]\nmin_field_G = 0.5\nmax_field_G = 0.5\n", "t").config.has_value())
      << "an empty band accepts no field either";
  EXPECT_TRUE(parse_config("[mag]\nmin_field_G = 0.4\nmax_field_G = 0.5\n", "t").config.has_value());
}

TEST(NodeConfig, ARateWhoseFrameCannotHoldTheBudgetsIsRefusedWithBothFigures) {
  // The defaults add up to 5470 us: 100 Hz (10 ms) holds them, 1000 Hz (1 ms) does not.
  EXPECT_EQ(budget_total_us(BudgetConfig{}), 5470.0);
  const ConfigResult r = parse_config("[frame]\nrate_Hz = 1000\n", "t");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("keys 'budget.*_us' add up to 5470 us, more than one frame (1000 us at "
                                       "'frame.rate_Hz' = 1000)"));
  EXPECT_TRUE(parse_config("[frame]\nrate_Hz = 182\n", "t").config.has_value()) << "5470 us fits in 5495 us";
  EXPECT_FALSE(parse_config("[frame]\nrate_Hz = 183\n", "t").config.has_value()) << "5470 us exceeds 5464 us";
  const ConfigResult fitted = parse_config(std::string("[frame]\nrate_Hz = 1000\n") + kBudgetsFor1kHz, "t");
  EXPECT_TRUE(fitted.config.has_value()) << all_errors(fitted);
}

TEST(NodeConfig, ASensorIdWithAnEmbeddedNulIsRefused) {
  // "mmc-01\0x" would be stored and compared as "mmc-01": another sensor's calibration.
  const ConfigResult r = parse_config("[calibration]\nsensor_id = \"mmc-01\\u0000x\"\n", "t");
  EXPECT_FALSE(r.config.has_value());
  EXPECT_THAT(all_errors(r), HasSubstr("key 'calibration.sensor_id' must not contain a NUL byte"));
  EXPECT_FALSE(parse_config("[paths]\ncalibration_file = \"/tmp/a\\u0000b\"\n", "t").config.has_value())
      << "a path would name another file";
  EXPECT_TRUE(parse_config("[calibration]\nsensor_id = \"mmc-01x\"\n", "t").config.has_value());
}

TEST(NodeConfig, SetResetEveryNthFrameIsACountFromOneToAThousandDefaultEveryFrame) {
  EXPECT_EQ(NodeConfig{}.set_reset.cycle_every_frames, 1);
  const ConfigResult ten = parse_config("[set_reset]\ncycle_every_frames = 10\n", "t");
  ASSERT_TRUE(ten.config.has_value()) << all_errors(ten);
  EXPECT_EQ(ten.config->set_reset.cycle_every_frames, 10);
  EXPECT_TRUE(parse_config("[set_reset]\ncycle_every_frames = 1000\n", "t").config.has_value());
  for (const char* bad : {"0", "-3", "1001"}) {
    const ConfigResult r = parse_config(std::string("[set_reset]\ncycle_every_frames = ") + bad + "\n", "t");
    EXPECT_FALSE(r.config.has_value()) << bad;
    EXPECT_THAT(all_errors(r), HasSubstr(std::string("key 'set_reset.cycle_every_frames' = ") + bad +
                                         " is out of range [1, 1000]"));
  }
  EXPECT_THAT(all_errors(parse_config("[set_reset]\ncycle_every_frames = 2.5\n", "t")),
              HasSubstr("key 'set_reset.cycle_every_frames' must be an integer"));
}

TEST(NodeConfig, TheFormerSetResetPeriodKeyStillWorksAsTheNearestNumberOfFrames) {
  // The shipped file of the last release said cycle_period_ms = 10.0: an upgraded node must start.
  const ConfigResult shipped = parse_config("[set_reset]\ncycle_period_ms = 10.0\n", "t");
  ASSERT_TRUE(shipped.config.has_value()) << all_errors(shipped);
  EXPECT_EQ(shipped.config->set_reset.cycle_every_frames, 1);
  const ConfigResult tenth = parse_config("[frame]\nrate_Hz = 100\n[set_reset]\ncycle_period_ms = 100\n", "t");
  ASSERT_TRUE(tenth.config.has_value()) << all_errors(tenth);
  EXPECT_EQ(tenth.config->set_reset.cycle_every_frames, 10);
  const ConfigResult shorter = parse_config("[set_reset]\ncycle_period_ms = 2\n", "t");  // under a frame: every frame
  ASSERT_TRUE(shorter.config.has_value()) << all_errors(shorter);
  EXPECT_EQ(shorter.config->set_reset.cycle_every_frames, 1);
  const ConfigResult both = parse_config("[set_reset]\ncycle_period_ms = 10\ncycle_every_frames = 2\n", "t");
  EXPECT_FALSE(both.config.has_value());
  EXPECT_THAT(all_errors(both), HasSubstr("key 'set_reset.cycle_period_ms' and 'set_reset.cycle_every_frames' are both set"));
  EXPECT_THAT(all_errors(parse_config("[set_reset]\ncycle_period_ms = -1\n", "t")),
              HasSubstr("key 'set_reset.cycle_period_ms' = -1 is out of range"));
}

TEST(NodeConfig, BridgeSectionReadsTheCircuitAndTheStrapAndSourceAcceptsBridge) {
  const ConfigResult r = parse_config(
      "[sensors]\nsource = \"bridge:ads1015,gpiochip1:3;iio:mpu6050\"\n"
      "[bridge]\nadc = \"ads1015@1-0048\"\nx_channel = \"voltage0-voltage1\"\ny_channel = \"voltage2\"\n"
      "z_channel = \"voltage3\"\nsensitivity_V_per_G = [0.5, -0.64, 0.7]\noffset_V = [0, 1.65, 1.65]\n"
      "acc = \"mpu6050\"\nstrap_chip = \"gpiochip1\"\nstrap_set_line = 3\nstrap_reset_line = 4\n"
      "strap_set_level = 0\nstrap_reset_level = 0\n",
      "t");
  ASSERT_TRUE(r.config.has_value()) << all_errors(r);
  const BridgeConfig& b = r.config->bridge;
  EXPECT_EQ(b.x_channel, "voltage0-voltage1");
  EXPECT_EQ(b.sensitivity_V_per_G, (std::vector<double>{0.5, -0.64, 0.7}));
  EXPECT_EQ(b.offset_V[1], 1.65);
  EXPECT_EQ(b.strap_reset_line, 4);
  EXPECT_EQ(b.strap_set_level, 0);  // two lines: both active low is fine
}

TEST(NodeConfig, BridgeKeysThatCannotWorkAreErrorsNamingThem) {
  const auto errors_of = [](const std::string& text) { return all_errors(parse_config("[bridge]\n" + text, "t")); };
  EXPECT_THAT(errors_of("strap_set_level = 1\nstrap_reset_level = 1\n"),
              HasSubstr("'bridge.strap_set_level' and 'bridge.strap_reset_level' must differ with one strap line"));
  EXPECT_THAT(errors_of("strap_set_line = 2\nstrap_reset_line = 2\n"), HasSubstr("'bridge.strap_reset_line' must differ"));
  EXPECT_THAT(errors_of("sensitivity_V_per_G = [0.64, 0, 0.64]\n"), HasSubstr("'bridge.sensitivity_V_per_G' must not hold a zero"));
  EXPECT_THAT(errors_of("y_channel = \"accel_x\"\n"), HasSubstr("'bridge.y_channel' must be an IIO voltage channel"));
  EXPECT_THAT(errors_of("z_channel = \"voltage0\"\n"), HasSubstr("must be three different channels"));
  EXPECT_THAT(errors_of("strap_set_level = 2\n"), HasSubstr("bridge.strap_set_level"));
  EXPECT_THAT(all_errors(parse_config("[sensors]\nsource = \"adc:x\"\n", "t")),
              HasSubstr("bridge:ADC[,STRAP][;iio:ACC[,GYRO]]"));
}
