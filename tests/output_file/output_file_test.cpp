// OutputFile: complete or absent, and it never replaces or follows what it must not (issue 14
// item 2). Devices are made with mknod in the test's own folder (the tests run as root), so a
// regression replaces a node there, never one in /dev.
#include "platform/linux/output_file.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <thread>
#include <fstream>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include "tests/support/csv_table.hpp"

using namespace strapdown;
using strapdown::testing::TempDir;
using ::testing::HasSubstr;

namespace {

std::string read_all(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::vector<std::string> entries(const TempDir& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.file(""))) names.push_back(e.path().filename());
  std::sort(names.begin(), names.end());
  return names;
}

bool write_file(OutputFile& out, const std::string& path, const std::string& text, std::string& error) {
  if (!out.open(path, error)) return false;
  std::fputs(text.c_str(), out.get());
  return out.commit(error);
}

}  // namespace

TEST(OutputFile, NothingIsVisibleUntilCommitAndNothingIsLeftWhenAbandoned) {
  TempDir dir;
  std::string error;
  {
    OutputFile out;
    ASSERT_TRUE(out.open(dir.file("a.csv"), error)) << error;
    std::fputs("half a file", out.get());
    std::fflush(out.get());
    EXPECT_TRUE(entries(dir).empty()) << "an unnamed temporary has no name in the folder";
  }
  EXPECT_TRUE(entries(dir).empty());
  OutputFile out;
  ASSERT_TRUE(write_file(out, dir.file("a.csv"), "whole\n", error)) << error;
  EXPECT_EQ(entries(dir), std::vector<std::string>{"a.csv"});
  EXPECT_EQ(read_all(dir.file("a.csv")), "whole\n");
}

TEST(OutputFile, ANamedTemporaryIsFreshHiddenAndRemovedWhenAbandoned) {
  TempDir dir;
  std::string error;
  {
    OutputFile out(OutputFile::Temporary::kNamed);
    ASSERT_TRUE(out.open(dir.file("a.csv"), error)) << error;
    const std::string tmp = out.temporary_path();
    EXPECT_THAT(tmp, HasSubstr("/.a.csv."));
    EXPECT_TRUE(std::filesystem::exists(tmp));
  }
  EXPECT_TRUE(entries(dir).empty());
  OutputFile out(OutputFile::Temporary::kNamed);
  ASSERT_TRUE(write_file(out, dir.file("a.csv"), "whole\n", error)) << error;
  EXPECT_EQ(entries(dir), std::vector<std::string>{"a.csv"});
}

TEST(OutputFile, ALinkPlantedAtTheOldTemporaryNameIsNeverFollowed) {
  TempDir dir;
  std::ofstream(dir.file("victim.txt")) << "precious\n";
  std::filesystem::create_symlink(dir.file("victim.txt"), dir.file("sol.csv.tmp"));
  for (const auto kind : {OutputFile::Temporary::kUnnamed, OutputFile::Temporary::kNamed}) {
    OutputFile out(kind);
    std::string error;
    ASSERT_TRUE(write_file(out, dir.file("sol.csv"), "solution\n", error)) << error;
    EXPECT_EQ(read_all(dir.file("victim.txt")), "precious\n");
    EXPECT_TRUE(std::filesystem::is_symlink(dir.file("sol.csv.tmp")));
    EXPECT_EQ(read_all(dir.file("sol.csv")), "solution\n");
  }
}

TEST(OutputFile, ASymbolicLinkAsTheOutputStaysALinkAndItsTargetIsReplaced) {
  TempDir dir;
  std::ofstream(dir.file("real.csv")) << "old\n";
  std::filesystem::create_symlink("real.csv", dir.file("latest.csv"));
  OutputFile out;
  std::string error;
  ASSERT_TRUE(write_file(out, dir.file("latest.csv"), "new\n", error)) << error;
  EXPECT_TRUE(std::filesystem::is_symlink(dir.file("latest.csv")));
  EXPECT_EQ(read_all(dir.file("real.csv")), "new\n");
}

TEST(OutputFile, ALinkToNothingIsRefused) {
  TempDir dir;
  std::filesystem::create_symlink(dir.file("nowhere/x.csv"), dir.file("dangling.csv"));
  OutputFile out;
  std::string error;
  EXPECT_FALSE(out.open(dir.file("dangling.csv"), error));
  EXPECT_THAT(error, HasSubstr("a symbolic link to nothing"));
}

TEST(OutputFile, ADeviceIsWrittenInPlaceNotReplacedByAFile) {
  TempDir dir;
  ASSERT_EQ(mknod(dir.file("null").c_str(), S_IFCHR | 0666, makedev(1, 3)), 0) << "needs root, as tools/test.sh runs";
  OutputFile out;
  std::string error;
  ASSERT_TRUE(write_file(out, dir.file("null"), "rows\n", error)) << error;
  struct stat st {};
  ASSERT_EQ(lstat(dir.file("null").c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  EXPECT_EQ(entries(dir), std::vector<std::string>{"null"});
}

TEST(OutputFile, AFullDeviceIsAnErrorAndStaysADevice) {
  TempDir dir;
  ASSERT_EQ(mknod(dir.file("full").c_str(), S_IFCHR | 0666, makedev(1, 7)), 0) << "needs root, as tools/test.sh runs";
  OutputFile out;
  std::string error;
  EXPECT_FALSE(write_file(out, dir.file("full"), std::string(1 << 17, 'x'), error));
  EXPECT_THAT(error, HasSubstr("No space left on device"));
  struct stat st {};
  ASSERT_EQ(lstat(dir.file("full").c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
}

TEST(OutputFile, AFifoIsWrittenInPlace) {
  TempDir dir;
  ASSERT_EQ(mkfifo(dir.file("fifo").c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] { got = read_all(dir.file("fifo")); });
  OutputFile out;
  std::string error;
  EXPECT_TRUE(write_file(out, dir.file("fifo"), "through the fifo\n", error)) << error;
  reader.join();
  EXPECT_EQ(got, "through the fifo\n");
  struct stat st {};
  ASSERT_EQ(lstat(dir.file("fifo").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
}

TEST(OutputFile, AReplacedFileKeepsItsPermissions) {
  TempDir dir;
  std::ofstream(dir.file("a.csv")) << "old\n";
  ASSERT_EQ(chmod(dir.file("a.csv").c_str(), 0640), 0);
  OutputFile out;
  std::string error;
  ASSERT_TRUE(write_file(out, dir.file("a.csv"), "new\n", error)) << error;
  struct stat st {};
  ASSERT_EQ(stat(dir.file("a.csv").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
}

TEST(OutputFile, ADirectoryOrABlockDeviceIsRefused) {
  TempDir dir;
  OutputFile out;
  std::string error;
  EXPECT_FALSE(out.open(dir.file(""), error));
  EXPECT_THAT(error, HasSubstr("it is a directory"));
  ASSERT_EQ(mknod(dir.file("disk").c_str(), S_IFBLK | 0600, makedev(7, 0)), 0) << "needs root, as tools/test.sh runs";
  EXPECT_FALSE(out.open(dir.file("disk"), error));
  EXPECT_THAT(error, HasSubstr("a block device"));
}

TEST(OutputFile, SameFileIsFoundThroughLinksAndNotForSpecialFiles) {
  TempDir dir;
  std::ofstream(dir.file("rec.csv")) << "rows\n";
  std::filesystem::create_symlink("rec.csv", dir.file("link.csv"));
  std::filesystem::create_hard_link(dir.file("rec.csv"), dir.file("hard.csv"));
  EXPECT_TRUE(same_regular_file(dir.file("rec.csv"), dir.file("rec.csv")));
  EXPECT_TRUE(same_regular_file(dir.file("rec.csv"), dir.file("link.csv")));
  EXPECT_TRUE(same_regular_file(dir.file("rec.csv"), dir.file("hard.csv")));
  EXPECT_FALSE(same_regular_file(dir.file("rec.csv"), dir.file("other.csv")));
  EXPECT_FALSE(same_regular_file("/dev/null", "/dev/null"));
  EXPECT_TRUE(same_output(dir.file("new.csv"), dir.file("./new.csv")));
  EXPECT_TRUE(same_output(dir.file("rec.csv"), dir.file("link.csv")));
  EXPECT_FALSE(same_output(dir.file("new.csv"), dir.file("new2.csv")));
  EXPECT_TRUE(same_output("-", "-"));
}
