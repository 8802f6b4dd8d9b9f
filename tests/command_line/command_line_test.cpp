// The command line's contract: exit codes, error messages, and no partial output left behind.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/support/csv_table.hpp"

using namespace strapdown::testing;
using ::testing::HasSubstr;

namespace {
void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
}  // namespace

TEST(CommandLine, MalformedSensorsCsvExitsTwoNamingTheLineAndLeavesNoOutput) {
  TempDir dir;
  write(dir.file("bad.csv"), "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C\n"
                             "0,0.2,0,0.4,0,0,-1,20\n0.01,0.2,x,0.4,0,0,-1,20\n");
  std::string out;
  EXPECT_EQ(run_strapdown("replay --input " + dir.file("bad.csv") + " --output " + dir.file("sol.csv"), &out), 2);
  EXPECT_THAT(out, HasSubstr("line 3, column 'mag_y_G'"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("sol.csv")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("sol.csv.tmp")));
}

TEST(CommandLine, MissingInputFileExitsTwo) {
  TempDir dir;
  std::string out;
  EXPECT_EQ(run_strapdown("replay --input " + dir.file("none.csv") + " --output " + dir.file("sol.csv"), &out), 2);
  EXPECT_THAT(out, HasSubstr("cannot read"));
}

TEST(CommandLine, BadConfigExitsTwoNamingTheKey) {
  TempDir dir;
  write(dir.file("c.toml"), "[monitor]\nhold_time_s = \"long\"\n");
  std::string out;
  EXPECT_EQ(run_strapdown("simulate --profile static --duration 1 --output " + dir.file("s.csv") + " --config " + dir.file("c.toml"), &out), 2);
  EXPECT_THAT(out, HasSubstr("monitor.hold_time_s"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("s.csv")));
}

TEST(CommandLine, UnknownOptionOrProfileExitsTwo) {
  TempDir dir;
  EXPECT_EQ(run_strapdown("simulate --profile loop --duration 1 --output " + dir.file("s.csv")), 2);
  EXPECT_EQ(run_strapdown("replay --frobnicate"), 2);
  EXPECT_EQ(run_strapdown(""), 2);
}

TEST(CommandLine, SimulateWritesTheSensorsContractColumns) {
  TempDir dir;
  ASSERT_EQ(run_strapdown("simulate --profile swing --duration 2 --rate 50 --output " + dir.file("s.csv")), 0);
  const auto rows = read_csv(dir.file("s.csv"));
  ASSERT_EQ(rows.size(), 100u);
  for (const char* column : {"time_s", "mag_x_G", "mag_y_G", "mag_z_G", "acc_x_g", "acc_y_g", "acc_z_g", "temp_C"}) {
    EXPECT_TRUE(rows[0].contains(column)) << column;
  }
}

TEST(CommandLine, ReplayWritesOneSolutionRowPerInputSample) {
  TempDir dir;
  ASSERT_EQ(run_strapdown("simulate --profile static --heading-deg 45 --duration 3 --rate 100 --output " + dir.file("s.csv")), 0);
  ASSERT_EQ(run_strapdown("replay --input " + dir.file("s.csv") + " --output " + dir.file("o.csv")), 0);
  const auto rows = read_csv(dir.file("o.csv"));
  ASSERT_EQ(rows.size(), 300u);
  for (const char* column : {"time_s", "heading_mag_deg", "pitch_deg", "roll_deg", "heading_valid", "flags"}) {
    EXPECT_TRUE(rows[0].contains(column)) << column;
  }
  EXPECT_NEAR(rows.back().at("heading_mag_deg"), 45.0, 0.5);
  EXPECT_EQ(rows.back().at("heading_valid"), 1.0);
}

TEST(CommandLine, ErrbudgetPrintsTheNotesFiguresBesideOurs) {
  std::string out;
  EXPECT_EQ(run_strapdown("errbudget --trials 2000 --dips-deg 40", &out), 0);
  EXPECT_THAT(out, HasSubstr("magnetic sensor total"));
  EXPECT_THAT(out, HasSubstr("0.98"));
}

TEST(CommandLine, RunExecutesTheSimulatedFlightForTheGivenDuration) {
  TempDir dir;
  std::string out;
  EXPECT_EQ(run_strapdown("run --duration 1 --can-log " + dir.file("can.log") + " --calibration " + dir.file("cal.bin"), &out), 0);
  EXPECT_THAT(out, HasSubstr("100 frames"));
  EXPECT_THAT(out, HasSubstr("resources: CPU"));
  // Without a CAN interface the frames went to the candump log, in candump -l format.
  std::ifstream log(dir.file("can.log"));
  std::string first;
  std::getline(log, first);
  EXPECT_THAT(first, ::testing::MatchesRegex(R"(\([0-9]+\.[0-9]{6}\) vcan0 [0-9A-F]{3}#[0-9A-F]+)")) << first;
}

TEST(CommandLine, CalibrateOverCanAndFromAFileAreExclusiveAndBadCombinationsAreBadInput) {
  TempDir dir;
  std::string out;
  EXPECT_EQ(run_strapdown("calibrate --can vcan0 --input " + dir.file("s.csv") + " --node 1", &out), 2) << out;
  EXPECT_THAT(out, ::testing::HasSubstr("is for the file mode"));
  EXPECT_EQ(run_strapdown("calibrate --can vcan0", &out), 2) << out;
  EXPECT_THAT(out, ::testing::HasSubstr("--node"));
  EXPECT_EQ(run_strapdown("calibrate --input " + dir.file("s.csv") + " --output " + dir.file("c.bin") + " --node 1", &out), 2);
  EXPECT_THAT(out, ::testing::HasSubstr("need --can"));
  EXPECT_EQ(run_strapdown("calibrate --method ellipsoid", &out), 2) << out;
  EXPECT_EQ(run_strapdown("calibrate --can no-such-can0 --node 1", &out), 2) << out;
  EXPECT_EQ(run_strapdown("calibrate --can vcan0 --node 0", &out), 2) << "node 0 is the broadcast address";
}

// Issue 13 item 1, issue 14 item 11: '-' is standard input / output, never a file named '-'.
TEST(CommandLine, DashIsStandardInputAndOutputForSimulateAndReplay) {
  TempDir dir;
  const std::string in_dir = "cd " + dir.file("") + " && " + strapdown_binary();
  ASSERT_EQ(std::system((in_dir + " simulate --profile static --duration 2 --rate 50 --output - > s.csv").c_str()), 0);
  ASSERT_EQ(std::system((in_dir + " replay --input - --output - < s.csv > o.csv").c_str()), 0);
  EXPECT_FALSE(std::filesystem::exists(dir.file("-")));
  EXPECT_EQ(read_csv(dir.file("s.csv")).size(), 100u);
  const auto rows = read_csv(dir.file("o.csv"));
  ASSERT_EQ(rows.size(), 100u);
  EXPECT_TRUE(rows[0].contains("heading_mag_deg"));
}

TEST(CommandLine, HeaderOnlySensorsCsvExitsTwoAndWritesNothing) {
  TempDir dir;
  write(dir.file("h.csv"), "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C\n");
  std::string out;
  EXPECT_EQ(run_strapdown("replay --input " + dir.file("h.csv") + " --output " + dir.file("sol.csv"), &out), 2);
  EXPECT_THAT(out, HasSubstr("line 1: a header and no data rows"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("sol.csv")));
  EXPECT_EQ(run_strapdown("calibrate --input " + dir.file("h.csv") + " --output " + dir.file("cal.bin"), &out), 2);
  EXPECT_THAT(out, HasSubstr("line 1: a header and no data rows"));
}

TEST(CommandLine, ErrorAfterManyRowsStillLeavesNoPartialOutput) {
  TempDir dir;
  ASSERT_EQ(run_strapdown("simulate --profile static --duration 20 --rate 100 --output " + dir.file("s.csv")), 0);
  std::ofstream(dir.file("s.csv"), std::ios::app) << "99,0.2,0,0.4,0,0,oops,20,0,0,0\n";
  std::string out;
  EXPECT_EQ(run_strapdown("replay --input " + dir.file("s.csv") + " --output " + dir.file("sol.csv"), &out), 2);
  EXPECT_THAT(out, HasSubstr("line 2002, column 'acc_z_g': not a number: 'oops'"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("sol.csv")));
  for (const auto& entry : std::filesystem::directory_iterator(dir.file(""))) {
    EXPECT_EQ(entry.path().filename(), "s.csv") << "left behind: " << entry.path();
  }
}
