// The command line's contract: exit codes, error messages, and no partial output left behind.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <iterator>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <poll.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include "interfaces/flags.hpp"
#include "tests/support/csv_table.hpp"

using namespace strapdown::testing;
using ::testing::HasSubstr;
using ::testing::Not;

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

namespace {
// The run summary's first line, "strapdown run: N frames, M overruns, L late frames" (other
// "strapdown run: " lines, on stderr, come before it).
bool run_summary_frames(const std::string& out, unsigned long long& frames, unsigned& late) {
  unsigned overruns = 0;
  for (std::size_t p = out.find("strapdown run: "); p != std::string::npos; p = out.find("strapdown run: ", p + 1)) {
    if (std::sscanf(out.c_str() + p, "strapdown run: %llu frames, %u overruns, %u late frames", &frames, &overruns, &late) == 3) {
      return true;
    }
  }
  return false;
}
}  // namespace

TEST(CommandLine, RunExecutesTheSimulatedFlightForTheGivenDuration) {
  TempDir dir;
  std::string out;
  EXPECT_EQ(run_strapdown("run --duration 1 --can-log " + dir.file("can.log") + " --calibration " + dir.file("cal.bin"), &out), 0);
  // --duration is time: 1 s at 100 Hz is 100 frames when none was late; a frame late by more than
  // a period (a loaded machine) re-anchors the schedule and the skipped frames are missing.
  unsigned long long frames = 0;
  unsigned late = 0, outages = 0;
  ASSERT_TRUE(run_summary_frames(out, frames, late)) << out;
  const std::size_t outage_at = out.find("outages: ");
  ASSERT_NE(outage_at, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + outage_at, "outages: %u", &outages), 1) << out;
  if (late == 0 && outages == 0) {
    EXPECT_EQ(frames, 100u) << out;
  } else {
    EXPECT_LT(frames, 100u) << out;
    EXPECT_GE(frames, 50u) << out;
  }
  EXPECT_THAT(out, HasSubstr("resources: CPU"));
  // Without a CAN interface the frames went to the candump log, in candump -l format.
  std::ifstream log(dir.file("can.log"));
  std::string first;
  std::getline(log, first);
  EXPECT_THAT(first, ::testing::MatchesRegex(R"(\([0-9]+\.[0-9]{6}\) vcan0 [0-9A-F]{3}#[0-9A-F]+)")) << first;
}

TEST(CommandLine, RunOnAFullDiskCountsTheLostCanLogFramesAndExitsThree) {
  TempDir dir;
  std::string out;
  EXPECT_EQ(run_strapdown("run --duration 1 --sensors sim:static --can-log /dev/full --calibration " +
                              dir.file("cal.bin"),
                          &out),
            3)
      << out;
  EXPECT_THAT(out, ::testing::ContainsRegex("CAN .*: 0 frames sent, [1-9][0-9]* dropped \\(0 queue full, [1-9][0-9]* errors\\)"));
  EXPECT_THAT(out, ::testing::ContainsRegex("CAN log: [1-9][0-9]* frames not written \\(No space left on device\\)"));
  EXPECT_THAT(out, HasSubstr("the CAN log lost"));
}

TEST(CommandLine, AConfigThatIsAFolderOrAnEndlessDeviceExitsTwoAtOnceNamingIt) {
  TempDir dir;
  std::string out;
  const std::string sim = "simulate --profile static --duration 1 --output " + dir.file("s.csv") + " --config ";
  std::filesystem::create_directory(dir.file("conf.d"));
  EXPECT_EQ(run_strapdown(sim + dir.file("conf.d"), &out), 2) << out;
  EXPECT_THAT(out, HasSubstr("config file '" + dir.file("conf.d") + "' is a folder, not a file"));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(run_strapdown("run --duration 1 --config /dev/zero", &out), 2) << out;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  EXPECT_THAT(out, HasSubstr("config file '/dev/zero' is larger than 1048576 bytes: not a config file"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("s.csv")));
}

TEST(CommandLine, CrossKeyConfigErrorsExitTwoNamingTheKeys) {
  TempDir dir;
  const std::string sim = "simulate --profile static --duration 1 --output " + dir.file("s.csv") + " --config ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"[mag]\nmin_field_G = 0.9\nmax_field_G = 0.6\n", "key 'mag.min_field_G' = 0.9 must be below 'mag.max_field_G' = 0.6"},
      {"[frame]\nrate_Hz = 1000\n", "keys 'budget.*_us' add up to 5470 us, more than one frame (1000 us"},
      {"[calibration]\nsensor_id = \"mmc\\u0000other\"\n", "key 'calibration.sensor_id' must not contain a NUL byte"},
  };
  for (const auto& [toml, message] : cases) {
    write(dir.file("c.toml"), toml);
    std::string out;
    EXPECT_EQ(run_strapdown(sim + dir.file("c.toml"), &out), 2) << toml;
    EXPECT_THAT(out, HasSubstr(message)) << toml;
  }
}

TEST(CommandLine, MonitorDecodesTheGoodLinesAndCountsTheMalformedOnes) {
  TempDir dir;
  {
    std::ofstream log(dir.file("mixed.log"), std::ios::binary);
    log << "(1436509052.249713) vcan0 137#0102000740B00000\n"
        << "not a candump line\n"
        << "\n"  // a blank line is no line at all
        << "(1436509052.259713) vcan0 13" << '\0' << "#0102000740B00000\n"  // binary inside a line
        << std::string(100'000, 'x') << "\n"                                // one endless line counts once
        << "(1436509052.269713) vcan0 137#0102000740B00000\n";
  }
  std::string out;
  EXPECT_EQ(run_strapdown("monitor - < " + dir.file("mixed.log"), &out), 0) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n') - 1, 2) << "two decoded lines and the summary:\n" << out;
  EXPECT_THAT(out, HasSubstr("137 BodyPitchAngle"));
  EXPECT_THAT(out, HasSubstr("strapdown monitor: 2 frames, 3 malformed lines (not candump -L lines; the first is line 2)"));
}

TEST(CommandLine, MonitorOfNothingButBinaryDataExitsTwoInBoundedMemory) {
  std::string out;
  EXPECT_EQ(run_strapdown("monitor - < /dev/null", &out), 0) << "an empty bus is not an error: " << out;
  EXPECT_THAT(out, HasSubstr("0 frames, no malformed lines"));
  // 64 MB of NULs without a newline (a sparse file): one line, read in pieces, never held whole.
  TempDir dir;
  {
    const int fd = open(dir.file("zeros").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_EQ(ftruncate(fd, 64 << 20), 0);
    close(fd);
  }
  const std::string binary = strapdown_binary();
  const pid_t pid = fork();
  if (pid == 0) {
    const int in = open(dir.file("zeros").c_str(), O_RDONLY);
    const int capture = open(dir.file("out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(in, STDIN_FILENO);
    dup2(capture, STDOUT_FILENO);
    dup2(capture, STDERR_FILENO);
    execl(binary.c_str(), binary.c_str(), "monitor", "-", static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  ASSERT_EQ(wait4(pid, &status, 0, &usage), pid);
  std::ifstream captured(dir.file("out"));
  const std::string text((std::istreambuf_iterator<char>(captured)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << text;
  EXPECT_THAT(text, HasSubstr("0 frames, 1 malformed lines"));
  EXPECT_THAT(text, HasSubstr("no line of the input was a candump log line: not a CAN log"));
#if !defined(__SANITIZE_ADDRESS__)
  // (Not under AddressSanitizer: its shadow memory and quarantine are the resident set there; the
  // plain build holds the bound.)
  EXPECT_LT(usage.ru_maxrss, 32'000L) << "kB: the 64 MB line was held in memory";
#endif
  EXPECT_EQ(run_strapdown("monitor - < /dev/urandom --duration 1", &out), 2) << "random bytes, for a second: " << out;
  EXPECT_THAT(out, HasSubstr("no line of the input was a candump log line"));
}

TEST(CommandLine, MonitorRefusesADbcThatIsACandumpLogOrEndless) {
  TempDir dir;
  write(dir.file("can.log"), "(1436509052.249713) vcan0 137#0102000740B00000\n");
  std::string out;
  EXPECT_EQ(run_strapdown("monitor --dbc " + dir.file("can.log") + " - < " + dir.file("can.log"), &out), 2) << out;
  EXPECT_THAT(out, HasSubstr("no messages (no BO_ line in 1 lines): not a DBC file"));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(run_strapdown("monitor --dbc /dev/urandom - < /dev/null", &out), 2) << out;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  EXPECT_THAT(out, HasSubstr("DBC file '/dev/urandom' is larger than 16777216 bytes: not a DBC file"));
}

TEST(CommandLine, RunReportsAStallAsOneOutageWithItsLengthAndTheClockJump) {
  TempDir dir;
  const std::string binary = strapdown_binary(), log = dir.file("can.log"), cal = dir.file("cal.bin");
  const pid_t pid = fork();
  if (pid == 0) {
    const int capture = open(dir.file("out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(capture, STDOUT_FILENO);
    dup2(capture, STDERR_FILENO);
    execl(binary.c_str(), binary.c_str(), "run", "--sensors", "sim:static", "--duration", "4", "--can-log",
          log.c_str(), "--calibration", cal.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Stop it only once the loop runs (frames in the log), or the stall would be start-up time.
  for (int i = 0; i < 200 && !(std::filesystem::exists(log) && std::filesystem::file_size(log) > 0); ++i) usleep(25'000);
  usleep(300'000);
  ASSERT_EQ(kill(pid, SIGSTOP), 0);
  usleep(1'500'000);
  ASSERT_EQ(kill(pid, SIGCONT), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  std::ifstream captured(dir.file("out"));
  const std::string out((std::istreambuf_iterator<char>(captured)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << out;
  // Parsed by hand: std::regex trips GCC 12's -Wmaybe-uninitialized in the sanitizer build.
  const std::size_t at = out.find("outages: ");
  ASSERT_NE(at, std::string::npos) << out;
  int outages = -1, clock_jumps = -1;
  double longest_ms = -1.0;
  ASSERT_EQ(std::sscanf(out.c_str() + at, "outages: %d, longest %lf ms", &outages, &longest_ms), 2) << out;
  const std::size_t jumps = out.find("clock jumps: ", at);
  ASSERT_NE(jumps, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + jumps, "clock jumps: %d", &clock_jumps), 1) << out;
  // Frames late by a period on a loaded machine are outages too; the stall is the one >= 1.4 s.
  EXPECT_GE(outages, 1) << out;
  EXPECT_GE(longest_ms, 1400.0) << out;
  EXPECT_LT(longest_ms, 3000.0) << out;
  EXPECT_GE(clock_jumps, 1) << "a 1.5 s leap of the monotonic clock is more than a second forward: " << out;
  // --duration 4 is 4 s of time, not 400 frames: the 1.5 s stopped cost frames, not time.
  unsigned long long frames = 0;
  unsigned late = 0;
  ASSERT_TRUE(run_summary_frames(out, frames, late)) << out;
  EXPECT_LE(frames, 400u - 140u) << "the stopped 1.5 s has no frames and the run still ends at 4 s: " << out;
  EXPECT_GE(frames, 100u) << out;
}

// can.bitrate_bps / can.max_bus_share_pct: the CANaerospace set is 327 frames/s, 35.3 % of
// 125 kbit/s with worst-case stuffing (29.0 % nominal); CAN-FIX 147 frames/s, 12.4 %.
TEST(CommandLine, RunWarnsOnStderrWhenItsFramesExceedTheConfiguredShareOfTheBusAndRunsAnyway) {
  TempDir dir;
  auto run_with = [&](const std::string& can_section, const std::string& extra, std::string& err) {
    write(dir.file("c.toml"), "[can]\n" + can_section);
    const std::string command = strapdown_binary() + " run --sensors sim:static --duration 0.1 --config " +
                                dir.file("c.toml") + " --can-log " + dir.file("x.log") + " --calibration " +
                                dir.file("cal.bin") + extra + " >" + dir.file("out") + " 2>" + dir.file("err");
    const int status = std::system(command.c_str());
    std::ifstream in(dir.file("err"));
    err.assign(std::istreambuf_iterator<char>(in), {});
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  std::string err;
  EXPECT_EQ(run_with("bitrate_bps = 125000\nmax_bus_share_pct = 1\n", "", err), 0) << err;
  EXPECT_THAT(err, HasSubstr("strapdown run: warning: this node's 327 frames/s take 35.3 % of a 125 kbit/s bus with "
                             "worst-case bit stuffing (29.0 % nominal), more than can.max_bus_share_pct = 1 %"));
  EXPECT_TRUE(std::filesystem::file_size(dir.file("x.log")) > 0);  // and it ran
  std::ifstream out(dir.file("out"));
  const std::string stdout_text(std::istreambuf_iterator<char>(out), {});
  EXPECT_THAT(stdout_text, Not(HasSubstr("warning")));
  // Just above and just below the worst case; the default (250 kbit/s, 25 %) is quiet.
  EXPECT_EQ(run_with("bitrate_bps = 125000\nmax_bus_share_pct = 35.2\n", "", err), 0);
  EXPECT_THAT(err, HasSubstr("warning: this node's 327 frames/s take 35.3 %"));
  EXPECT_EQ(run_with("bitrate_bps = 125000\nmax_bus_share_pct = 35.4\n", "", err), 0);
  EXPECT_THAT(err, Not(HasSubstr("warning")));
  EXPECT_EQ(run_with("", "", err), 0);
  EXPECT_THAT(err, Not(HasSubstr("warning")));
  // The profile's own set: CAN-FIX at 125k is under 25 %, over 10 %.
  EXPECT_EQ(run_with("bitrate_bps = 125000\n", " --profile canfix", err), 0);
  EXPECT_THAT(err, Not(HasSubstr("warning")));
  EXPECT_EQ(run_with("bitrate_bps = 125000\nmax_bus_share_pct = 10\n", " --profile canfix", err), 0);
  EXPECT_THAT(err, HasSubstr("warning: this node's 147 frames/s take 12.4 %"));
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

// Issue 14 item 3: an output that is one of the inputs is refused before anything is written.
TEST(CommandLine, OutputThatIsTheInputIsRefusedAndTheRecordingKept) {
  TempDir dir;
  ASSERT_EQ(run_strapdown("simulate --profile static --duration 1 --rate 50 --output " + dir.file("s.csv")), 0);
  const auto before = read_csv(dir.file("s.csv"));
  std::filesystem::create_symlink("s.csv", dir.file("link.csv"));
  std::filesystem::create_hard_link(dir.file("s.csv"), dir.file("hard.csv"));
  for (const char* output : {"s.csv", "link.csv", "hard.csv"}) {
    std::string out;
    EXPECT_EQ(run_strapdown("replay --input " + dir.file("s.csv") + " --output " + dir.file(output), &out), 2) << output;
    EXPECT_THAT(out, HasSubstr("is the input file")) << output;
  }
  std::string out;
  EXPECT_EQ(std::system(("cd " + dir.file("") + " && " + strapdown_binary() +
                         " replay --input - --output s.csv < s.csv 2>err.txt").c_str()) >> 8, 2);
  EXPECT_EQ(read_csv(dir.file("s.csv")).size(), before.size());
  EXPECT_EQ(read_csv(dir.file("s.csv")).back().at("mag_x_G"), before.back().at("mag_x_G"));
  EXPECT_EQ(run_strapdown("calibrate --input " + dir.file("s.csv") + " --output " + dir.file("s.csv"), &out), 2);
  EXPECT_THAT(out, HasSubstr("is the input file"));
  EXPECT_EQ(read_csv(dir.file("s.csv")).size(), before.size());
}

TEST(CommandLine, SimulateRefusesTruthAndOutputInTheSameFile) {
  TempDir dir;
  std::string out;
  EXPECT_EQ(run_strapdown("simulate --profile static --duration 1 --output " + dir.file("x.csv") + " --truth " +
                              dir.file("./x.csv"), &out), 2);
  EXPECT_THAT(out, HasSubstr("are the same file"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.csv")));
  EXPECT_EQ(run_strapdown("simulate --profile static --duration 1 --output - --truth -", &out), 2);
}

// Issue 14 item 11: a failed --truth keeps no --output (both are complete before either appears).
TEST(CommandLine, AFailedTruthKeepsNoOutput) {
  TempDir dir;
  ASSERT_EQ(mknod(dir.file("full").c_str(), S_IFCHR | 0666, makedev(1, 7)), 0) << "needs root, as tools/test.sh runs";
  std::string out;
  EXPECT_EQ(run_strapdown("simulate --profile static --duration 30 --output " + dir.file("s.csv") + " --truth " +
                              dir.file("full"), &out), 2);
  EXPECT_THAT(out, HasSubstr("No space left on device"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("s.csv")));
  struct stat st {};
  ASSERT_EQ(lstat(dir.file("full").c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode)) << "the device was replaced by a file";
}

TEST(CommandLine, ReplayToADeviceWritesInPlace) {
  TempDir dir;
  ASSERT_EQ(run_strapdown("simulate --profile static --duration 1 --rate 50 --output " + dir.file("s.csv")), 0);
  ASSERT_EQ(mknod(dir.file("null").c_str(), S_IFCHR | 0666, makedev(1, 3)), 0) << "needs root, as tools/test.sh runs";
  ASSERT_EQ(mknod(dir.file("full").c_str(), S_IFCHR | 0666, makedev(1, 7)), 0);
  EXPECT_EQ(run_strapdown("replay --input " + dir.file("s.csv") + " --output " + dir.file("null")), 0);
  std::string out;
  EXPECT_EQ(run_strapdown("replay --input " + dir.file("s.csv") + " --output " + dir.file("full"), &out), 2);
  EXPECT_THAT(out, HasSubstr("No space left on device"));
  for (const char* device : {"null", "full"}) {
    struct stat st {};
    ASSERT_EQ(lstat(dir.file(device).c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << device << " was replaced by a file";
  }
}

TEST(CommandLine, UnknownSubcommandSaysSo) {
  std::string out;
  EXPECT_EQ(run_strapdown("frobnicate --input x", &out), 2);
  EXPECT_THAT(out, HasSubstr("unknown subcommand 'frobnicate'"));
  EXPECT_THAT(out, HasSubstr("replay"));
}

namespace {

// Starts `strapdown ARGS` in dir with a pipe as its standard input; returns its pid and the pipe.
struct Running {
  pid_t pid;
  int input;
};
Running start_strapdown(const TempDir& dir, const std::vector<std::string>& args) {
  int in[2];
  EXPECT_EQ(pipe(in), 0);
  const std::string binary = strapdown_binary();
  const std::string errors = dir.file("stderr.txt");
  const std::string folder = dir.file("");
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(in[0], STDIN_FILENO);
    close(in[0]);
    close(in[1]);
    const int err = open(errors.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(err, STDERR_FILENO);
    if (chdir(folder.c_str()) != 0) _exit(126);
    std::vector<char*> argv{const_cast<char*>(binary.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(binary.c_str(), argv.data());
    _exit(127);
  }
  close(in[0]);
  return {pid, in[1]};
}

// Waits (at most 30 s) until the process has a file open in dir other than its stderr: its output.
bool wait_until_writing(pid_t pid, const TempDir& dir) {
  const std::string folder = std::filesystem::canonical(dir.file("")).string();
  for (int i = 0; i < 3000; ++i) {
    std::error_code ec;
    for (const auto& fd : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec)) {
      const std::string target = std::filesystem::read_symlink(fd.path(), ec).string();
      if (target.rfind(folder, 0) == 0 && target.find("stderr.txt") == std::string::npos) return true;
    }
    usleep(10000);
  }
  return false;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace

// Issue 14 item 6: a terminating signal mid-run leaves no temporary and no output, says where it
// stopped, and the process ends by that signal.
TEST(CommandLine, SignalsDuringReplayLeaveNoTemporaryAndSayWhereItStopped) {
  for (const int signal : {SIGTERM, SIGINT, SIGHUP}) {
    TempDir dir;
    Running r = start_strapdown(dir, {"replay", "--input", "-", "--output", "sol.csv"});
    const std::string rows = "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C\n"
                             "0,0.2,0,0.4,0,0,-1,20\n0.01,0.2,0,0.4,0,0,-1,20\n";
    ASSERT_EQ(write(r.input, rows.data(), rows.size()), static_cast<ssize_t>(rows.size()));
    ASSERT_TRUE(wait_until_writing(r.pid, dir));
    usleep(200000);  // replay is now blocked reading the pipe, its output open
    kill(r.pid, signal);
    int status = 0;
    waitpid(r.pid, &status, 0);
    close(r.input);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == signal) << "status " << status;
    const std::string errors = read_text(dir.file("stderr.txt"));
    const char* name = signal == SIGTERM ? "SIGTERM" : signal == SIGINT ? "SIGINT" : "SIGHUP";
    EXPECT_THAT(errors, HasSubstr(std::string("stopped by ") + name));
    EXPECT_THAT(errors, HasSubstr(" rows (standard input line "));
    EXPECT_THAT(errors, HasSubstr("no output written"));
    for (const auto& e : std::filesystem::directory_iterator(dir.file(""))) {
      EXPECT_EQ(e.path().filename(), "stderr.txt") << "left behind: " << e.path();
    }
  }
}

TEST(CommandLine, SignalsDuringSimulateLeaveNoTemporary) {
  for (const int signal : {SIGTERM, SIGINT, SIGHUP}) {
    TempDir dir;
    Running r = start_strapdown(dir, {"simulate", "--profile", "cruise", "--duration", "1000000", "--rate", "100",
                                      "--output", "s.csv", "--truth", "t.csv"});
    ASSERT_TRUE(wait_until_writing(r.pid, dir));
    kill(r.pid, signal);
    int status = 0;
    waitpid(r.pid, &status, 0);
    close(r.input);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == signal) << "status " << status;
    EXPECT_THAT(read_text(dir.file("stderr.txt")), HasSubstr("no output written"));
    for (const auto& e : std::filesystem::directory_iterator(dir.file(""))) {
      EXPECT_EQ(e.path().filename(), "stderr.txt") << "left behind: " << e.path();
    }
  }
}

// Issue 14 item 4: every numeric option finite and in range, exit code 2 naming it. Each of
// these once ran forever, wrote nonsense or printed nan.
TEST(CommandLine, EveryNumericOptionMustBeFiniteAndInRange) {
  TempDir dir;
  const std::string sim = "simulate --profile turn --output " + dir.file("s.csv") + " ";
  const std::vector<std::pair<std::string, std::string>> attacks = {
      {sim + "--duration nan", "not a finite number"},
      {sim + "--duration inf", "not a finite number"},
      {sim + "--duration 0", "outside (0, 1e+07]"},
      {sim + "--duration 1e400", "not a finite number"},
      {sim + "--rate nan", "not a finite number"},
      {sim + "--heading-deg nan", "not a finite number"},
      {sim + "--speed-kt 0", "outside (0, 1000]"},
      {sim + "--speed-kt -5", "outside (0, 1000]"},
      {sim + "--roll-rate-deg-s 0", "outside (0, 360]"},
      {sim + "--tilt-limit-deg 90", "outside [0, 90)"},
      {sim + "--field-G 0", "outside (0, 10]"},
      {sim + "--hard-iron-mG 1,nan,3", "not a finite number"},
      {sim + "--gyro --gyro-bias-dps nan,0,0", "not a finite number"},
      {sim + "--vibration-g inf", "not a finite number"},
      {sim + "--slip-fraction 2", "outside [-1, 1]"},
      {sim + "--duration 0.001 --rate 100", "no sample at all"},
      {"run --duration nan", "not a finite number"},
      {"run --duration -1", "outside [0, 1e+09]"},
      {"declination --lat nan --lon 0", "not a finite number"},
      {"declination --lat 0 --lon inf", "not a finite number"},
      {"errbudget --dips-deg 90", "outside (-90, 90)"},
      {"errbudget --dips-deg 40 nan", "not a finite number"},
      {"errbudget --max-tilt-deg nan", "not a finite number"},
      {"errbudget --horizontal-field-mG x", "'x' is not a number"},
      {"replay --input a.csv --output b.csv --lat nan --lon 0", "not a finite number"},
      {"calibrate --input a.csv --output c.bin --timeout-s nan", "not a finite number"},
      {"monitor - --duration nan", "not a finite number"},
  };
  for (const auto& [args, message] : attacks) {
    std::string out;
    EXPECT_EQ(run_strapdown(args, &out), 2) << args << "\n" << out;
    EXPECT_THAT(out, HasSubstr(message)) << args;
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("s.csv")));
  // ... and the ranges' ends that are allowed still are.
  std::string out;
  EXPECT_EQ(run_strapdown("errbudget --trials 100 --dips-deg 89.9 -89.9", &out), 0) << out;
  EXPECT_EQ(run_strapdown(sim + "--duration 0.01 --rate 100 --heading-deg -360 --speed-kt 1000", &out), 0) << out;
}

namespace {
// Runs `strapdown ARGS` with its standard error on a pseudo-terminal; returns what it drew there.
std::string stderr_on_a_terminal(const std::vector<std::string>& args) {
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  EXPECT_GE(master, 0);
  EXPECT_EQ(grantpt(master), 0);
  EXPECT_EQ(unlockpt(master), 0);
  const std::string slave_name = ptsname(master);
  const std::string binary = strapdown_binary();
  const pid_t pid = fork();
  if (pid == 0) {
    const int slave = open(slave_name.c_str(), O_RDWR);
    dup2(slave, STDERR_FILENO);
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, STDOUT_FILENO);
    std::vector<char*> argv{const_cast<char*>(binary.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(binary.c_str(), argv.data());
    _exit(127);
  }
  std::string text;
  int status = 0;
  char buffer[4096];
  for (;;) {
    pollfd p{master, POLLIN, 0};
    if (poll(&p, 1, 100) > 0) {
      const ssize_t n = read(master, buffer, sizeof buffer);
      if (n > 0) {
        text.append(buffer, static_cast<std::size_t>(n));
        continue;
      }
      // n <= 0: the last slave closed (EIO, and POLLHUP for ever after): the child is ending.
      waitpid(pid, &status, 0);
      break;
    }
    if (waitpid(pid, &status, WNOHANG) == pid) break;
  }
  close(master);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << text;
  return text;
}
}  // namespace

// Issue 13 item 6: progress with rate and time left on a terminal, never into a pipe or a file.
TEST(CommandLine, ProgressBarOnATerminalOnlyAndNotWithQuiet) {
  TempDir dir;
  const std::string sensors = dir.file("s.csv"), solution = dir.file("o.csv");
  const std::string on_tty = stderr_on_a_terminal({"simulate", "--profile", "static", "--duration", "30", "--output", sensors});
  EXPECT_THAT(on_tty, HasSubstr("100 %"));
  EXPECT_THAT(on_tty, HasSubstr("frames/s"));
  EXPECT_THAT(on_tty, HasSubstr("ETA"));
  const std::string replay_tty = stderr_on_a_terminal({"replay", "--input", sensors, "--output", solution});
  EXPECT_THAT(replay_tty, HasSubstr("3000 rows"));
  EXPECT_THAT(replay_tty, HasSubstr("rows/s"));
  EXPECT_THAT(replay_tty, HasSubstr("ETA"));
  EXPECT_THAT(stderr_on_a_terminal({"replay", "--quiet", "--input", sensors, "--output", solution}),
              ::testing::Not(HasSubstr("rows/s")));
  std::string piped;
  ASSERT_EQ(run_strapdown("replay --input " + sensors + " --output " + solution, &piped), 0);
  EXPECT_THAT(piped, ::testing::Not(HasSubstr("rows/s")));
}

// Issue 10 deliverable 1: the rate gyro in sensors.csv, written by simulate when its gyro is
// fitted, and replayed as an AHRS.
namespace {
constexpr const char* kSensorsHeader =
    "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,tilt_pitch_deg,tilt_roll_deg,flags";
constexpr std::uint32_t kAhrsFlag = strapdown::flag::kAhrs;

std::string first_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}
}  // namespace

TEST(CommandLine, SimulateWritesTheGyroColumnsExactlyWhenItsGyroIsFitted) {
  TempDir dir;
  const std::string sim = "simulate --profile swing --swing-rate-deg-s 10 --duration 2 --rate 50 --output ";
  ASSERT_EQ(run_strapdown(sim + dir.file("plain.csv")), 0);
  EXPECT_EQ(first_line(dir.file("plain.csv")), kSensorsHeader);
  const std::string with_gyro = std::string(kSensorsHeader) + ",gyro_x_dps,gyro_y_dps,gyro_z_dps";
  ASSERT_EQ(run_strapdown(sim + dir.file("flag.csv") + " --gyro"), 0);
  EXPECT_EQ(first_line(dir.file("flag.csv")), with_gyro);
  write(dir.file("gyro.toml"), "[gyro]\npresent = true\n");
  ASSERT_EQ(run_strapdown(sim + dir.file("config.csv") + " --config " + dir.file("gyro.toml")), 0);
  EXPECT_EQ(first_line(dir.file("config.csv")), with_gyro);
  // A level swing clockwise at 10 deg/s is a yaw rate r of +10 deg/s about body z (down).
  const auto rows = read_csv(dir.file("flag.csv"));
  ASSERT_EQ(rows.size(), 100u);
  double sum_r = 0;
  for (const auto& row : rows) sum_r += row.at("gyro_z_dps");
  EXPECT_NEAR(sum_r / static_cast<double>(rows.size()), 10.0, 1.0);
}

TEST(CommandLine, AGyroRecordingReplaysAsAnAhrsAndWithoutItsColumnsAsACompass) {
  TempDir dir;
  ASSERT_EQ(run_strapdown("simulate --profile static --heading-deg 45 --gyro --duration 20 --rate 100 --output " +
                          dir.file("gyro.csv")), 0);
  std::string out;
  ASSERT_EQ(run_strapdown("replay --input " + dir.file("gyro.csv") + " --output " + dir.file("ahrs.csv"), &out), 0) << out;
  const std::vector<std::string> modes = read_text_column(dir.file("ahrs.csv"), "heading_mode");
  ASSERT_EQ(modes.size(), 2000u);
  EXPECT_EQ(modes.back(), "slaved");
  EXPECT_TRUE(static_cast<std::uint32_t>(read_csv(dir.file("ahrs.csv")).back().at("flags")) & kAhrsFlag);

  // The same samples without the gyro columns: compass-only, even when the config says a gyro is fitted.
  copy_without_last_columns(dir.file("gyro.csv"), dir.file("compass.csv"), 3);
  ASSERT_EQ(first_line(dir.file("compass.csv")), kSensorsHeader);
  write(dir.file("gyro.toml"), "[gyro]\npresent = true\n");
  for (const std::string& config : std::vector<std::string>{"", " --config " + dir.file("gyro.toml")}) {
    ASSERT_EQ(run_strapdown("replay --input " + dir.file("compass.csv") + " --output " + dir.file("c.csv") + config, &out), 0)
        << out;
    if (config.empty()) {
      EXPECT_THAT(out, ::testing::Not(HasSubstr("gyro")));
    } else {
      EXPECT_THAT(out, HasSubstr("config gyro.present = true, but"));
      EXPECT_THAT(out, HasSubstr("replayed compass-only"));
    }
    const auto rows = read_csv(dir.file("c.csv"));
    ASSERT_EQ(rows.size(), 2000u);
    for (const std::string& mode : read_text_column(dir.file("c.csv"), "heading_mode")) {
      ASSERT_TRUE(mode == "magnetic" || mode == "none") << mode;
    }
    for (const auto& row : rows) ASSERT_FALSE(static_cast<std::uint32_t>(row.at("flags")) & kAhrsFlag);
    EXPECT_NEAR(rows.back().at("heading_mag_deg"), 45.0, 0.5);
  }
}

TEST(CommandLine, APartialSetOfGyroColumnsOrABadRateExitsTwoNamingTheColumn) {
  TempDir dir;
  write(dir.file("partial.csv"), "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,gyro_x_dps,gyro_y_dps\n"
                                 "0,0.2,0,0.4,0,0,-1,20,0,0\n0.01,0.2,0,0.4,0,0,-1,20,0,0\n");
  std::string out;
  EXPECT_EQ(run_strapdown("replay --input " + dir.file("partial.csv") + " --output " + dir.file("sol.csv"), &out), 2);
  EXPECT_THAT(out, HasSubstr("line 1: missing gyro column 'gyro_z_dps'"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("sol.csv")));
  write(dir.file("bad.csv"), "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,gyro_x_dps,gyro_y_dps,gyro_z_dps\n"
                             "0,0.2,0,0.4,0,0,-1,20,0,0,0\n0.01,0.2,0,0.4,0,0,-1,20,0,fast,0\n");
  EXPECT_EQ(run_strapdown("replay --input " + dir.file("bad.csv") + " --output " + dir.file("sol.csv"), &out), 2);
  EXPECT_THAT(out, HasSubstr("line 3, column 'gyro_y_dps': not a number: 'fast'"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("sol.csv")));
}

// ---- strapdown swing (issue 12): the installer's compass swing ----
namespace {

// A planar calibration of the simulated unit (no iron installed): the store a swing starts from.
void make_calibration(const TempDir& dir) {
  std::string out;
  ASSERT_EQ(run_strapdown("simulate --profile swing --duration 70 --output " + dir.file("swing.csv"), &out), 0) << out;
  ASSERT_EQ(run_strapdown("calibrate --method planar --input " + dir.file("swing.csv") + " --output " + dir.file("cal.bin"), &out), 0)
      << out;
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A 2 deg misaligned mounting the calibration did not see: the sensor's field rotated about z.
const char* kMisaligned2deg = "--soft-iron 0.99939,0.034899,0,-0.034899,0.99939,0,0,0,1";

}  // namespace

TEST(CommandLine, SwingOnTheSimulatorFitsStoresAndPrintsTheDeviationCard) {
  TempDir dir;
  make_calibration(dir);
  write(dir.file("answers.txt"), std::string(12, '\n'));
  std::string out;
  ASSERT_EQ(run_strapdown("swing --sensors sim --calibration " + dir.file("cal.bin") + " --answers " + dir.file("answers.txt") +
                              " " + kMisaligned2deg + " --card-png " + dir.file("card.png") + " --card-pdf " + dir.file("card.pdf"),
                          &out),
            0)
      << out;
  EXPECT_THAT(out, HasSubstr("heading 000: indicated"));
  EXPECT_THAT(out, HasSubstr("heading 330: indicated"));
  EXPECT_THAT(out, HasSubstr(" FOR   STEER   residual"));
  EXPECT_THAT(out, HasSubstr("ACCEPTED: deviation coefficients written to"));
  double a = 0, b = 0, c = 0, d = 0, e = 0;
  const auto at = out.find("\nA ");
  ASSERT_NE(at, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + at, "\nA %lf B %lf C %lf D %lf E %lf", &a, &b, &c, &d, &e), 5) << out;
  EXPECT_NEAR(std::abs(a), 2.0, 0.2) << out;  // the mounting error is the constant term
  double before = 0, rms = 0, max = 0;
  const auto sw = out.find("swing: 12 headings;");
  ASSERT_NE(sw, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + sw, "swing: 12 headings; deviation before correction rms %lf deg; residual after correction rms %lf deg, max %lf",
                        &before, &rms, &max), 3) << out;
  EXPECT_GT(before, 1.8);
  EXPECT_LT(max, 0.3);  // Table 1 sensors, 5 s averaged at each heading
  EXPECT_EQ(file_bytes(dir.file("card.png")).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(file_bytes(dir.file("card.pdf")).substr(0, 5), "%PDF-");
  // Stored: `calibration show` reads the coefficients back, and a replay applies them.
  ASSERT_EQ(run_strapdown("calibration show " + dir.file("cal.bin"), &out), 0);
  EXPECT_THAT(out, HasSubstr("deviation (swing)      A "));
  EXPECT_THAT(out, HasSubstr("12 headings"));
  // A second swing measures the compass without the first one's correction: it replaces the
  // coefficients (A about 2 deg again), it does not stack a correction on a correction (A about 0).
  ASSERT_EQ(run_strapdown("swing --sensors sim --calibration " + dir.file("cal.bin") + " --answers " + dir.file("answers.txt") +
                              " " + kMisaligned2deg,
                          &out),
            0)
      << out;
  const auto again = out.find("\nA ");
  ASSERT_NE(again, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + again, "\nA %lf", &a), 1);
  EXPECT_NEAR(std::abs(a), 2.0, 0.2) << out;
  EXPECT_THAT(out, HasSubstr("sequence 3"));
}

TEST(CommandLine, SwingRefusesAHeadingWhileTheAircraftMovesAndStoresNothing) {
  TempDir dir;
  make_calibration(dir);
  const std::string before = file_bytes(dir.file("cal.bin"));
  write(dir.file("answers.txt"), "\n\n\n");
  std::string out;
  EXPECT_EQ(run_strapdown("swing --sensors sim:swing --swing-rate-deg-s 5 --rest-timeout-s 10 --max-tries 2 --calibration " +
                              dir.file("cal.bin") + " --answers " + dir.file("answers.txt"),
                          &out),
            1)
      << out;
  EXPECT_THAT(out, HasSubstr("REFUSED heading 000: not at rest"));
  EXPECT_THAT(out, HasSubstr("turn_gate"));
  EXPECT_THAT(out, HasSubstr("refused 2 times"));
  EXPECT_THAT(out, HasSubstr("nothing stored"));
  // In flight (a standard-rate turn) likewise.
  EXPECT_EQ(run_strapdown("swing --sensors sim:turn --straight-s 0 --rest-timeout-s 10 --max-tries 1 --calibration " +
                              dir.file("cal.bin") + " --answers " + dir.file("answers.txt"),
                          &out),
            1)
      << out;
  EXPECT_THAT(out, HasSubstr("REFUSED heading 000: not at rest"));
  EXPECT_EQ(file_bytes(dir.file("cal.bin")), before);
}

TEST(CommandLine, SwingAnswersThatAreNotHeadingsOrRunOutExitTwoNamingTheLine) {
  TempDir dir;
  make_calibration(dir);
  const std::string before = file_bytes(dir.file("cal.bin"));
  write(dir.file("bad.txt"), "ok\n# a comment\nnorth\n");
  std::string out;
  EXPECT_EQ(run_strapdown("swing --calibration " + dir.file("cal.bin") + " --answers " + dir.file("bad.txt"), &out), 2) << out;
  EXPECT_THAT(out, HasSubstr("line 3: 'north' is not a heading"));
  write(dir.file("short.txt"), "\n030\n");
  EXPECT_EQ(run_strapdown("swing --points 8 --calibration " + dir.file("cal.bin") + " --answers " + dir.file("short.txt"), &out), 2);
  EXPECT_THAT(out, HasSubstr("ended after 2 of 8 headings; nothing stored"));
  write(dir.file("quit.txt"), "\nquit\n");
  EXPECT_EQ(run_strapdown("swing --calibration " + dir.file("cal.bin") + " --answers " + dir.file("quit.txt"), &out), 1);
  EXPECT_THAT(out, HasSubstr("stopped by the installer"));
  EXPECT_EQ(run_strapdown("swing --points 10 --calibration " + dir.file("cal.bin"), &out), 2);
  EXPECT_EQ(run_strapdown("swing --sensors iio:x --calibration " + dir.file("cal.bin") + " --answers " + dir.file("quit.txt"), &out), 2);
  EXPECT_THAT(out, HasSubstr("--sensors must be sim, sim:PROFILE or replay:FILE"));
  EXPECT_EQ(file_bytes(dir.file("cal.bin")), before);
}

TEST(CommandLine, SwingWithoutACalibrationExitsTwoSayingCalibrateFirst) {
  TempDir dir;
  write(dir.file("answers.txt"), std::string(12, '\n'));
  std::string out;
  EXPECT_EQ(run_strapdown("swing --calibration " + dir.file("none.bin") + " --answers " + dir.file("answers.txt"), &out), 2);
  EXPECT_THAT(out, HasSubstr("calibrate first"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("none.bin")));
}

TEST(CommandLine, SwingFromARecordingTakesEachHeadingAtTheNextRestAfterAMove) {
  // A recorded swing: 8 stops of 10 s on the rose (simulated, with the 2 deg mounting error),
  // 2 s apart: the gap between stops restarts the node's rates, as the tow from line to line does.
  // Recorded at 50 Hz, half the configured frame rate: the 5 s averaged are 5 s of the recording.
  TempDir dir;
  make_calibration(dir);
  std::ofstream recording(dir.file("rose.csv"));
  std::string out;
  for (int i = 0; i < 8; ++i) {
    const std::string stop = dir.file("stop" + std::to_string(i) + ".csv");
    ASSERT_EQ(run_strapdown("simulate --profile static --duration 10 --rate 50 --heading-deg " + std::to_string(45 * i) + " " +
                                kMisaligned2deg + " --seed " + std::to_string(10 + i) + " --output " + stop,
                            &out),
              0)
        << out;
    std::ifstream in(stop);
    std::string line;
    std::getline(in, line);
    if (i == 0) recording << line << '\n';
    while (std::getline(in, line)) {
      const auto comma = line.find(',');
      char time[32];
      std::snprintf(time, sizeof time, "%.9f", std::stod(line.substr(0, comma)) + 12.0 * i);
      recording << time << line.substr(comma) << '\n';
    }
  }
  recording.close();
  write(dir.file("answers.txt"), std::string(8, '\n'));
  ASSERT_EQ(run_strapdown("swing --points 8 --sensors replay:" + dir.file("rose.csv") + " --calibration " + dir.file("cal.bin") +
                              " --answers " + dir.file("answers.txt"),
                          &out),
            0)
      << out;
  EXPECT_THAT(out, HasSubstr("heading 315: indicated"));
  EXPECT_THAT(out, ::testing::Not(HasSubstr("REFUSED")));
  EXPECT_THAT(out, HasSubstr("* between swing headings: interpolated"));  // 8 points: 030, 060 ... are not measured
  double a = 0;
  const auto at = out.find("\nA ");
  ASSERT_NE(at, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + at, "\nA %lf", &a), 1);
  EXPECT_NEAR(std::abs(a), 2.0, 0.2) << out;
  // One stop too few in the recording for 8 headings plus one more: it ends, nothing stored.
  write(dir.file("nine.txt"), std::string(8, '\n') + "\n");
  EXPECT_EQ(run_strapdown("swing --points 12 --sensors replay:" + dir.file("rose.csv") + " --calibration " + dir.file("cal.bin") +
                              " --answers " + dir.file("nine.txt"),
                          &out),
            2);
  EXPECT_THAT(out, HasSubstr("the recording ended at heading"));
}

TEST(CommandLine, SwingOnTheSimulatorStandsTheAircraftOnMagneticHeadingsWhateverTheDeclination) {
  // The rose's lines are magnetic: with 10 deg of declination and no iron error, no deviation.
  TempDir dir;
  make_calibration(dir);
  write(dir.file("decl.toml"), "[sim]\ndeclination_deg = 10.0\n");
  write(dir.file("answers.txt"), std::string(8, '\n'));
  std::string out;
  ASSERT_EQ(run_strapdown("swing --points 8 --no-store --config " + dir.file("decl.toml") + " --calibration " + dir.file("cal.bin") +
                              " --answers " + dir.file("answers.txt"),
                          &out),
            0)
      << out;
  double a = 99;
  const auto at = out.find("\nA ");
  ASSERT_NE(at, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + at, "\nA %lf", &a), 1);
  EXPECT_LT(std::abs(a), 0.2) << out;
  EXPECT_THAT(out, HasSubstr("not stored (--no-store)"));
}
