// dbc_reader: what is not a DBC is refused, saying why, without reading an endless file to its end.
// (The reader against our own DBCs and the codec's tables: tests/can_codec.)
#include "libraries/dbc_reader/dbc_reader.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>

#include "tests/support/csv_table.hpp"

using namespace strapdown;
using ::testing::HasSubstr;
using strapdown::testing::TempDir;

TEST(DbcReader, ACandumpLogIsNotADbcWithNoMessages) {
  TempDir dir;
  std::ofstream(dir.file("can.log")) << "(1436509052.249713) vcan0 137#0102000740B00000\n"
                                        "(1436509052.259713) vcan0 12C#0102000740B00000\n";
  std::string error;
  EXPECT_FALSE(read_dbc_file(dir.file("can.log"), error).has_value());
  EXPECT_EQ(error, dir.file("can.log") + ": DBC: no messages (no BO_ line in 2 lines): not a DBC file");
}

TEST(DbcReader, AnEmptyTextIsNotADbc) {
  std::string error;
  EXPECT_FALSE(parse_dbc("", error).has_value());
  EXPECT_THAT(error, HasSubstr("no messages"));
}

TEST(DbcReader, OneMessageIsEnoughToBeADbc) {
  std::string error;
  const std::optional<DbcFile> dbc = parse_dbc("BO_ 311 P: 8 n\n SG_ P : 7|32@0- (1,0) [0|0] \"deg\" x\n", error);
  ASSERT_TRUE(dbc.has_value()) << error;
  EXPECT_EQ(dbc->messages.size(), 1u);
}

TEST(DbcReader, AnEndlessDeviceIsRefusedAtTheSizeLimitNotReadForever) {
  const auto start = std::chrono::steady_clock::now();
  std::string error;
  EXPECT_FALSE(read_dbc_file("/dev/urandom", error).has_value());
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_EQ(error, "DBC file '/dev/urandom' is larger than 16777216 bytes: not a DBC file");
}

TEST(DbcReader, AFolderIsRefusedAsAFolder) {
  std::string error;
  EXPECT_FALSE(read_dbc_file(STRAPDOWN_SOURCE_DIR "/dbc", error).has_value());
  EXPECT_EQ(error, "DBC file '" STRAPDOWN_SOURCE_DIR "/dbc' is a folder, not a file");
}
