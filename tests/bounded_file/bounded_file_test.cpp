// bounded_file: a whole file up to its limit, and a clear refusal for anything else a path can name.
#include "libraries/bounded_file/bounded_file.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace strapdown;
using ::testing::HasSubstr;

namespace {
std::string temp_file(const std::string& text) {
  static int n = 0;
  const std::string path = std::filesystem::temp_directory_path() /
                           ("strapdown-bounded-" + std::to_string(getpid()) + "-" + std::to_string(n++));
  std::ofstream(path, std::ios::binary) << text;
  return path;
}
}  // namespace

TEST(BoundedFile, AFileOfExactlyTheLimitIsReadWhole) {
  const std::string path = temp_file(std::string(100'000, 'x'));
  std::string error;
  const std::optional<std::string> text = read_bounded_file(path, 100'000, "test file", error);
  std::filesystem::remove(path);
  ASSERT_TRUE(text.has_value()) << error;
  EXPECT_EQ(text->size(), 100'000u);
}

TEST(BoundedFile, OneByteOverTheLimitIsRefusedNamingTheLimit) {
  const std::string path = temp_file(std::string(100'001, 'x'));
  std::string error;
  EXPECT_FALSE(read_bounded_file(path, 100'000, "test file", error).has_value());
  std::filesystem::remove(path);
  EXPECT_THAT(error, HasSubstr("is larger than 100000 bytes: not a test file"));
}

TEST(BoundedFile, AnEndlessDeviceIsRefusedAtTheLimit) {
  std::string error;
  EXPECT_FALSE(read_bounded_file("/dev/urandom", 1 << 20, "DBC file", error).has_value());
  EXPECT_EQ(error, "DBC file '/dev/urandom' is larger than 1048576 bytes: not a DBC file");
}

TEST(BoundedFile, AFolderIsRefusedAsAFolder) {
  std::string error;
  EXPECT_FALSE(read_bounded_file("/tmp", 1000, "config file", error).has_value());
  EXPECT_EQ(error, "config file '/tmp' is a folder, not a file");
}

TEST(BoundedFile, AMissingFileSaysWhy) {
  std::string error;
  EXPECT_FALSE(read_bounded_file("/nonexistent/x.toml", 1000, "config file", error).has_value());
  EXPECT_EQ(error, "cannot read config file '/nonexistent/x.toml': No such file or directory");
}

TEST(BoundedFile, AnEmptyFileIsEmptyText) {
  std::string error;
  const std::optional<std::string> text = read_bounded_file("/dev/null", 1000, "config file", error);
  ASSERT_TRUE(text.has_value()) << error;
  EXPECT_TRUE(text->empty());
}
