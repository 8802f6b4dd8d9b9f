#include "platform/linux/console_sink.hpp"

namespace strapdown {

ConsoleSink::ConsoleSink(std::FILE* out, bool tty) : out_(out), tty_(tty) {}

namespace {
// 359.96 would print as "360.0"; show it as the 0.0 it is.
double shown_heading(double deg) { return deg >= 359.95 ? 0.0 : deg; }
}  // namespace

void ConsoleSink::publish(const AttitudeSolution& s, const NodeStatus& status) {
  char names[256];
  int used = 0;
  names[0] = '\0';
  for (const FlagName& f : kFlagNames) {
    if ((s.flags & f.bit) && used < static_cast<int>(sizeof(names)) - 32) {
      used += std::snprintf(names + used, sizeof(names) - static_cast<std::size_t>(used), "%s%.*s",
                            used ? "," : "", static_cast<int>(f.name.size()), f.name.data());
    }
  }
  std::fprintf(out_, "%st=%8.2f s  hdg %6.1f%s %-8s true %6.1f%s  pitch %6.1f  roll %6.1f  rate %5.1f deg/s  overruns %u  flags %s%s",
               tty_ ? "\r\033[K" : "", to_seconds(s.time_ns), shown_heading(s.heading_mag_deg), s.heading_valid ? " " : "?", heading_mode_name(s.heading_mode),
               shown_heading(s.heading_true_deg), s.heading_true_valid ? " " : "?", s.pitch_deg, s.roll_deg, s.heading_rate_deg_s,
               status.overrun_count, used ? names : "-", tty_ ? "" : "\n");
  std::fflush(out_);
}

}  // namespace strapdown
