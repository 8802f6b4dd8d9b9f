// replay streams: a recording of any length from a pipe in the same, small memory. The stream is
// generated here and written into strapdown's standard input while its standard output is counted;
// the peak resident set is the child's own (wait4), measured at two lengths ten times apart.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <charconv>
#include <csignal>
#include <cstdint>
#include <fcntl.h>
#include <functional>
#include <string>
#include <sys/resource.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include "tests/support/csv_table.hpp"

using namespace strapdown::testing;
using ::testing::HasSubstr;

namespace {

struct Replayed {
  int exit_code = -1;
  long peak_rss_kB = 0;
  std::uint64_t output_lines = 0;
  std::string errors;
};

// Runs `strapdown replay --input - --output -`; `feed` writes the input into the given fd.
Replayed replay_through_pipes(const std::function<void(int)>& feed) {
  std::signal(SIGPIPE, SIG_IGN);  // strapdown may stop reading early (an error): writes then fail
  TempDir dir;
  const std::string errors_path = dir.file("stderr");
  int in[2], out[2];
  EXPECT_EQ(pipe2(in, O_CLOEXEC), 0);
  EXPECT_EQ(pipe2(out, O_CLOEXEC), 0);
  const std::string binary = strapdown_binary();
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(in[0], STDIN_FILENO);
    dup2(out[1], STDOUT_FILENO);
    const int err = open(errors_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(err, STDERR_FILENO);
    execl(binary.c_str(), binary.c_str(), "replay", "--input", "-", "--output", "-", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(in[0]);
  close(out[1]);
  std::thread writer([&] {
    feed(in[1]);
    close(in[1]);
  });
  Replayed r;
  char buffer[1 << 16];
  for (ssize_t n; (n = read(out[0], buffer, sizeof buffer)) > 0;) {
    for (ssize_t i = 0; i < n; ++i) r.output_lines += buffer[i] == '\n' ? 1 : 0;
  }
  close(out[0]);
  writer.join();
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.peak_rss_kB = usage.ru_maxrss;
  std::ifstream e(errors_path);
  r.errors.assign(std::istreambuf_iterator<char>(e), std::istreambuf_iterator<char>());
  return r;
}

bool write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = write(fd, p, n);
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

// A level flight at 100 Hz, each row padded by an ignored column of `pad_bytes` (so that a long
// stream is gigabytes without taking minutes to solve).
void write_recording(int fd, std::uint64_t rows, std::size_t pad_bytes) {
  const std::string header = "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,notes\n";
  if (!write_all(fd, header.data(), header.size())) return;
  const std::string tail = ",0.01,0.43,0.002,-0.001,-1.0,20.5," + std::string(pad_bytes, 'x') + "\n";
  std::string block;
  char stamp[64];
  for (std::uint64_t i = 0; i < rows; ++i) {
    const std::uint64_t ms = i * 10;
    char* p = std::to_chars(stamp, stamp + sizeof stamp, ms / 1000).ptr;
    *p++ = '.';
    *p++ = static_cast<char>('0' + ms / 100 % 10);
    *p++ = static_cast<char>('0' + ms / 10 % 10);
    *p++ = ',';
    block.append(stamp, p);
    block.append(i % 2 == 0 ? "0.25" : "0.2501");
    block.append(tail);
    if (block.size() > (1 << 20)) {
      if (!write_all(fd, block.data(), block.size())) return;
      block.clear();
    }
  }
  write_all(fd, block.data(), block.size());
}

}  // namespace

TEST(StreamingReplay, PeakMemoryDoesNotGrowWithTheLengthOfAGigabyteStream) {
  constexpr std::size_t kPad = 2000;
  constexpr std::uint64_t kShortRows = 100'000;  // 0.2 GB
  constexpr std::uint64_t kLongRows = 1'000'000;  // 2 GB
  const Replayed short_run = replay_through_pipes([&](int fd) { write_recording(fd, kShortRows, kPad); });
  ASSERT_EQ(short_run.exit_code, 0) << short_run.errors;
  EXPECT_EQ(short_run.output_lines, kShortRows + 1);
  const Replayed long_run = replay_through_pipes([&](int fd) { write_recording(fd, kLongRows, kPad); });
  ASSERT_EQ(long_run.exit_code, 0) << long_run.errors;
  EXPECT_EQ(long_run.output_lines, kLongRows + 1);
  std::printf("peak resident: %ld kB for %llu rows, %ld kB for %llu rows\n", short_run.peak_rss_kB,
              static_cast<unsigned long long>(kShortRows), long_run.peak_rss_kB,
              static_cast<unsigned long long>(kLongRows));
  EXPECT_LE(long_run.peak_rss_kB, 16 * 1024);
  EXPECT_LE(long_run.peak_rss_kB, short_run.peak_rss_kB + 1024) << "memory grows with the stream";
}

TEST(StreamingReplay, AStreamOfNulBytesIsAnErrorAtTheFirstLineNotAnEmptySuccess) {
  const Replayed r = replay_through_pipes([](int fd) {
    const std::string zeros(1 << 20, '\0');
    for (int i = 0; i < 64 && write_all(fd, zeros.data(), zeros.size()); ++i) {
    }
  });
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.errors, HasSubstr("standard input: line 1"));
  EXPECT_LE(r.peak_rss_kB, 16 * 1024);
}

TEST(StreamingReplay, AHeaderWithoutRowsFromAPipeIsAnError) {
  const Replayed r = replay_through_pipes([](int fd) {
    const std::string header = "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C\n";
    write_all(fd, header.data(), header.size());
  });
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.errors, HasSubstr("line 1: a header and no data rows"));
}
