// The systemd notify protocol of `strapdown run`, against a real NOTIFY_SOCKET datagram socket
// (what systemd listens on) and the real binary: READY=1 once, WATCHDOG=1 at half WATCHDOG_USEC,
// none while the process is stopped (a stalled loop), keep-alives again after it continues,
// STOPPING=1 on SIGTERM with a clean exit.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <string>
#include <vector>

#include "tests/support/csv_table.hpp"

using namespace strapdown::testing;

namespace {

using Clock = std::chrono::steady_clock;

struct Datagram {
  double t_s;
  std::string text;
};

class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path) : path_(path) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
    bound_ = fd_ >= 0 && bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~NotifySocket() {
    if (fd_ >= 0) close(fd_);
    unlink(path_.c_str());
  }
  bool bound() const { return bound_; }
  // Collects datagrams for `seconds`, time-stamped from `start`.
  void collect(double seconds, Clock::time_point start, std::vector<Datagram>& out) {
    const auto until = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < until) {
      pollfd p{fd_, POLLIN, 0};
      const int left_ms = static_cast<int>(std::chrono::duration<double, std::milli>(until - Clock::now()).count());
      if (poll(&p, 1, std::max(left_ms, 1)) <= 0) continue;
      char buf[512];
      const ssize_t n = recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) continue;
      out.push_back({std::chrono::duration<double>(Clock::now() - start).count(), std::string(buf, static_cast<std::size_t>(n))});
    }
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool bound_ = false;
};

pid_t start_node(const std::string& socket_path, const std::string& dir, std::uint64_t watchdog_us) {
  const pid_t pid = fork();
  if (pid == 0) {
    setenv("NOTIFY_SOCKET", socket_path.c_str(), 1);
    setenv("WATCHDOG_USEC", std::to_string(watchdog_us).c_str(), 1);
    setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
    const int null_fd = open("/dev/null", O_WRONLY);
    dup2(null_fd, STDOUT_FILENO);
    dup2(null_fd, STDERR_FILENO);
    const std::string bin = strapdown_binary();
    const std::string log = dir + "/can.log";
    const std::string cal = dir + "/cal.bin";
    execl(bin.c_str(), bin.c_str(), "run", "--sensors", "sim:cruise", "--can-log", log.c_str(), "--calibration",
          cal.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

std::vector<double> times_of(const std::vector<Datagram>& d, const std::string& text) {
  std::vector<double> t;
  for (const Datagram& g : d)
    if (g.text.find(text) != std::string::npos) t.push_back(g.t_s);
  return t;
}

}  // namespace

TEST(ServiceNotify, ReadyOnceKeepAlivesAtHalfTheWatchdogNoneWhileStalledAndStoppingOnTerm) {
  TempDir dir;
  const std::string socket_path = dir.file("notify.sock");
  NotifySocket notify(socket_path);
  ASSERT_TRUE(notify.bound()) << std::strerror(errno);

  constexpr std::uint64_t kWatchdogUs = 2'000'000;  // keep-alive every 1 s
  const auto start = Clock::now();
  const pid_t node = start_node(socket_path, dir.file("."), kWatchdogUs);
  ASSERT_GT(node, 0);
  std::vector<Datagram> running;
  notify.collect(4.0, start, running);

  // A stall: the whole process stopped for 3 s (longer than the watchdog).
  kill(node, SIGSTOP);
  const auto stopped_at = Clock::now();
  std::vector<Datagram> stalled;
  notify.collect(3.0, start, stalled);
  kill(node, SIGCONT);
  std::vector<Datagram> resumed;
  notify.collect(2.5, start, resumed);
  kill(node, SIGTERM);
  std::vector<Datagram> stopping;
  notify.collect(1.5, start, stopping);
  int status = 0;
  ASSERT_EQ(waitpid(node, &status, 0), node);

  // READY exactly once, within the start-up time (config, model, calibration, first frame).
  const std::vector<double> ready = times_of(running, "READY=1");
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_LT(ready[0], 3.0);
  EXPECT_TRUE(times_of(stalled, "READY=1").empty() && times_of(resumed, "READY=1").empty());

  // Keep-alives while running: one with READY, then one a second; no gap reaches the watchdog.
  const std::vector<double> alive = times_of(running, "WATCHDOG=1");
  ASSERT_GE(alive.size(), 3u);
  EXPECT_NEAR(alive.front(), ready[0], 0.1);
  for (std::size_t i = 1; i < alive.size(); ++i) {
    EXPECT_GT(alive[i] - alive[i - 1], 0.8) << i;
    EXPECT_LT(alive[i] - alive[i - 1], 1e-6 * kWatchdogUs) << i;
  }
  // Stopped: the loop does not run, so nothing is sent on its behalf.
  EXPECT_TRUE(stalled.empty()) << stalled.size() << " datagrams while stopped, first: " << stalled.front().text;
  // Continued: keep-alives again at once (the next frame sees the interval passed), then each second.
  const std::vector<double> again = times_of(resumed, "WATCHDOG=1");
  ASSERT_GE(again.size(), 2u);
  EXPECT_LT(again.front() - std::chrono::duration<double>(stopped_at - start).count() - 3.0, 0.5);
  // SIGTERM: STOPPING=1, then a clean exit with the summary.
  EXPECT_EQ(times_of(stopping, "STOPPING=1").size(), 1u);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

TEST(ServiceNotify, OutsideSystemdNothingIsSentAndTheNodeRuns) {
  TempDir dir;
  std::string out;
  // No NOTIFY_SOCKET: a plain run, which must still end normally with its summary.
  EXPECT_EQ(run_strapdown("run --duration 0.3 --can-log " + dir.file("can.log") + " --calibration " + dir.file("c.bin"), &out), 0);
  EXPECT_NE(out.find("frames"), std::string::npos) << out;
}
