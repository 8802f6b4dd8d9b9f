// candump_log_port: candump -l lines out, the same lines in (by their time offsets), and the node
// and the monitor working on such files where there is no CAN interface.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <fstream>
#include <sstream>

#include "platform/linux/candump_log_port.hpp"
#include "platform/sim/sim_clock.hpp"
#include "tests/support/csv_table.hpp"

using namespace strapdown;
using ::testing::ContainsRegex;
using ::testing::HasSubstr;
using ::testing::Not;
using strapdown::testing::TempDir;

namespace {
std::string read_all(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

TEST(CandumpLogPort, FormatsFramesAsCandumpLogLines) {
  CanFrame f;
  f.id = 0x137;
  f.dlc = 8;
  f.data = {0x01, 0x02, 0x00, 0x07, 0x40, 0xB0, 0x00, 0x00};
  char line[96];
  ASSERT_GT(format_candump_line(f, 1436509052'249713'000LL, "vcan0", line, sizeof line), 0u);
  EXPECT_STREQ(line, "(1436509052.249713) vcan0 137#0102000740B00000\n");
  CanFrame e;
  e.id = 0x1234567 | kCanExtendedFlag;
  e.dlc = 0;
  ASSERT_GT(format_candump_line(e, 5'000'001'000LL, "can0", line, sizeof line), 0u);
  EXPECT_STREQ(line, "(5.000001) can0 01234567#\n");
}

TEST(CandumpLogPort, ParsesCandumpLogLines) {
  CanFrame f;
  std::string_view iface;
  ASSERT_TRUE(parse_candump_line("(1436509052.249713) vcan0 137#0102000740B00000", f, &iface));
  EXPECT_EQ(iface, "vcan0");
  EXPECT_EQ(f.id, 0x137u);
  EXPECT_EQ(f.dlc, 8);
  EXPECT_EQ(f.data[4], 0x40);
  EXPECT_EQ(f.timestamp_ns, 1436509052'249713'000LL);
  ASSERT_TRUE(parse_candump_line("(1.5) can0 080#01000000\n", f));
  EXPECT_EQ(f.dlc, 4);
  EXPECT_EQ(f.timestamp_ns, 1'500'000'000);
  ASSERT_TRUE(parse_candump_line("(1.000000) can0 1FFFFFFF#", f));
  EXPECT_EQ(f.id, 0x1FFFFFFFu | kCanExtendedFlag);
}

TEST(CandumpLogPort, RejectsWhatIsNotAClassicFrameLine) {
  CanFrame f;
  for (const char* bad : {"", "garbage", "(1.0) can0", "(1.0) can0 137", "(1.0) can0 137#0", "(1.0) can0 800#00",
                          "(1.0) can0 137#R", "(1.0) can0 137##100", "(x.0) can0 137#00", "(1.0) can0 13#00",
                          "(1.0) can0 137#001122334455667788"}) {
    EXPECT_FALSE(parse_candump_line(bad, f)) << bad;
  }
}

TEST(CandumpLogPort, WritesSentFramesWithTheClocksTimeAndReadsThemBack) {
  TempDir dir;
  SimClock clock(1000 * kNsPerSecond);
  {
    CandumpLogPort port(&clock);
    std::string error;
    ASSERT_TRUE(port.open_output(dir.file("out.log"), "vcan0", error)) << error;
    CanFrame f;
    f.id = 129;
    f.dlc = 4;
    f.data = {1, 0, 5, 0};
    EXPECT_EQ(port.send(f), CanSendResult::kOk);
    clock.advance_ns(12'345'000);
    f.id = 311;
    EXPECT_EQ(port.send(f), CanSendResult::kOk);
    EXPECT_EQ(port.counters().tx_frames, 2u);
  }
  EXPECT_EQ(read_all(dir.file("out.log")), "(1000.000000) vcan0 081#01000500\n(1000.012345) vcan0 137#01000500\n");

  SimClock replay_clock(0);
  CandumpLogPort in(&replay_clock);
  std::string error;
  ASSERT_TRUE(in.open_input(dir.file("out.log"), error)) << error;
  CanFrame got;
  ASSERT_TRUE(in.receive(got));  // the first line at once
  EXPECT_EQ(got.id, 129u);
  EXPECT_FALSE(in.receive(got));  // the second 12.345 ms later
  replay_clock.advance_ns(12'345'000);
  ASSERT_TRUE(in.receive(got));
  EXPECT_EQ(got.id, 311u);
  EXPECT_FALSE(in.receive(got));
}

TEST(CandumpLogPort, EveryLineAFullDiskRefusesIsASendErrorWithItsReason) {
  SimClock clock(1000 * kNsPerSecond);
  CandumpLogPort port(&clock);
  std::string error;
  ASSERT_TRUE(port.open_output("/dev/full", "vcan0", error)) << error;
  CanFrame f;
  f.id = 0x137;
  f.dlc = 2;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(port.send(f), CanSendResult::kError) << "line " << i;
  EXPECT_EQ(port.counters().tx_frames, 0u);
  EXPECT_EQ(port.counters().tx_error, 5u);
  EXPECT_EQ(port.write_errors(), 5u);
  EXPECT_EQ(port.first_write_errno(), ENOSPC);
  EXPECT_TRUE(port.flush()) << "nothing is left buffered to fail again";
  EXPECT_EQ(port.write_errors(), 5u);
}

TEST(CandumpLogPort, AWritableLogCountsNoWriteErrors) {
  TempDir dir;
  CandumpLogPort port;
  std::string error;
  ASSERT_TRUE(port.open_output(dir.file("out.log"), "vcan0", error)) << error;
  CanFrame f;
  f.id = 0x137;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(port.send(f), CanSendResult::kOk);
  EXPECT_TRUE(port.flush());
  EXPECT_EQ(port.write_errors(), 0u);
  EXPECT_EQ(port.counters().tx_error, 0u);
  EXPECT_EQ(port.first_write_errno(), 0);
}

TEST(CandumpLogPort, AnUnreadableInputLineIsAnErrorNamingTheLine) {
  TempDir dir;
  std::ofstream(dir.file("bad.log")) << "(1.0) can0 080#01000000\nnot a frame\n";
  CandumpLogPort port;
  std::string error;
  EXPECT_FALSE(port.open_input(dir.file("bad.log"), error));
  EXPECT_THAT(error, HasSubstr("line 2"));
}

TEST(CandumpLogPort, TheNodeRunsWithoutCanAnsweringIdsFromAnInputLogAndTheMonitorDecodesItsLog) {
  TempDir dir;
  std::ofstream(dir.file("in.log")) << "(100.000000) vcan0 080#01000000\n(100.500000) vcan0 080#07000000\n";
  std::string out;
  ASSERT_EQ(strapdown::testing::run_strapdown("run --duration 3.5 --sensors sim:static --heading-deg 30 --can-log " +
                                                  dir.file("can.log") + " --can-input " + dir.file("in.log"), &out), 0)
      << out;
  EXPECT_THAT(out, HasSubstr("IDS answered 1"));
  const std::string log = read_all(dir.file("can.log"));
  EXPECT_THAT(log, HasSubstr(" vcan0 081#0110000001010000\n"));  // our IDS response, node 1
  EXPECT_THAT(log, HasSubstr(" vcan0 137#0102"));                // pitch frames, node 1, FLOAT
  ASSERT_EQ(strapdown::testing::run_strapdown("monitor - < " + dir.file("can.log"), &out), 0);
  EXPECT_THAT(out, HasSubstr("NodeServiceResponse NodeId=1 DataType=16(UCHAR4) ServiceCode=0(IDS identification)"));
  EXPECT_THAT(out, HasSubstr("MagneticHeading NodeId=1 DataType=2(FLOAT) ServiceCode=0(good)"));
  EXPECT_THAT(out, ContainsRegex("MagneticHeading=(29\\.9|30\\.0|30 )"));
  ASSERT_EQ(strapdown::testing::run_strapdown("monitor --dbc " + std::string(STRAPDOWN_SOURCE_DIR) +
                                                  "/dbc/strapdown-canfix.dbc - < " + dir.file("can.log"), &out), 0);
  EXPECT_THAT(out, Not(HasSubstr("MagneticHeading")));  // decoded per the DBC given
}

TEST(CandumpLogPort, AStampBeyondTheNanosecondRangeIsABadLineNotAnOverflow) {
  strapdown::CanFrame f;
  EXPECT_FALSE(strapdown::parse_candump_line("(99999999999.000000) can0 123#00", f, nullptr));
  EXPECT_FALSE(strapdown::parse_candump_line("(9223372037.000000) can0 123#00", f, nullptr));
  EXPECT_TRUE(strapdown::parse_candump_line("(1436509052.249713) vcan0 137#0102000740B00000", f, nullptr));
}
