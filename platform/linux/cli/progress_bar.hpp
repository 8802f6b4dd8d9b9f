// Progress of long work on standard error: a bar (when the total is known), the rate and the
// time left, redrawn at most 5 times a second. Only on a terminal: piped or redirected, stderr
// gets nothing but the messages that matter; --quiet turns it off on a terminal too.
#pragma once

#include <cstdint>
#include <cstdio>
#include <ctime>
#include <optional>
#include <unistd.h>

namespace strapdown::cli {

class ProgressBar {
 public:
  // `unit`: what is counted ("rows", "frames"); shown when enabled and stderr is a terminal.
  ProgressBar(const char* unit, bool quiet) : unit_(unit), on_(!quiet && ::isatty(STDERR_FILENO) != 0) {
    started_s_ = now_s();
    last_s_ = started_s_;
  }
  bool on() const { return on_; }

  // `done` units so far; `fraction` of the whole work when known (e.g. bytes read / file size).
  void update(std::uint64_t done, std::optional<double> fraction) {
    if (!on_ || (++calls_ & 1023u) != 0) return;  // looking at the clock every 1024 units is enough
    const double t = now_s();
    if (t - last_s_ < 0.2) return;
    last_s_ = t;
    draw(done, fraction, t);
  }
  // The last state, then a new line (call once at the end, done or not).
  void finish(std::uint64_t done, std::optional<double> fraction) {
    if (!on_) return;
    draw(done, fraction, now_s());
    std::fputc('\n', stderr);
  }

 private:
  static double now_s() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  }
  void draw(std::uint64_t done, std::optional<double> fraction, double t) {
    const double elapsed_s = t - started_s_;
    const double rate = elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
    char bar[32] = "";
    char eta[32] = "";
    if (fraction) {
      const double f = *fraction < 0 ? 0 : (*fraction > 1 ? 1 : *fraction);
      const int width = 24;
      const int filled = static_cast<int>(f * width);
      for (int i = 0; i < width; ++i) bar[i] = i < filled ? '#' : '.';
      bar[width] = '\0';
      if (f > 0) {
        const auto left_s = static_cast<long>(elapsed_s * (1 - f) / f + 0.5);
        std::snprintf(eta, sizeof eta, ", ETA %ld:%02ld:%02ld", left_s / 3600, left_s / 60 % 60, left_s % 60);
      }
      std::fprintf(stderr, "\r[%s] %3.0f %%  %llu %s, %.0f %s/s%s   ", bar, 100 * f,
                   static_cast<unsigned long long>(done), unit_, rate, unit_, eta);
    } else {
      std::fprintf(stderr, "\r%llu %s, %.0f %s/s   ", static_cast<unsigned long long>(done), unit_, rate, unit_);
    }
    std::fflush(stderr);
  }

  const char* unit_;
  bool on_;
  double started_s_ = 0;
  double last_s_ = 0;
  std::uint64_t calls_ = 0;
};

}  // namespace strapdown::cli
