// strapdown monitor: decodes CAN frames per a DBC file, from a SocketCAN interface or from
// candump log lines on standard input (`candump -L vcan0 | strapdown monitor -`). On a terminal
// it keeps a table (one row per ID: count, rate, newest values) redrawn five times a second;
// otherwise it prints one line per frame. A line from standard input that is not a candump log
// line is counted (and the first one named) in a summary on standard error at the end; a stream
// of nothing but such lines (binary data, the wrong file) is exit code 2.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <map>
#include <unistd.h>

#include "platform/linux/candump_log_port.hpp"
#include "platform/linux/cli/commands.hpp"
#include "libraries/dbc_reader/dbc_reader.hpp"
#include "platform/linux/cli/number_checks.hpp"
#include "platform/linux/socketcan_port.hpp"

#ifndef STRAPDOWN_DBC_DIR
#define STRAPDOWN_DBC_DIR "dbc"
#endif

namespace strapdown::cli {
namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

struct MonitorArgs {
  std::string dbc = std::string(STRAPDOWN_DBC_DIR) + "/strapdown-canaerospace.dbc";
  std::string can;        // interface
  std::string source;     // "-" = stdin
  double duration_s = 0;  // 0 = until EOF / SIGINT
  bool table = false;     // force the table (default: only on a terminal)
};

double mono_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

std::string format_values(const DbcMessage* m, const CanFrame& f) {
  std::string out;
  char buf[160];
  if (m == nullptr) {
    out = "?";
    for (int i = 0; i < f.dlc; ++i) {
      std::snprintf(buf, sizeof buf, " %02X", f.data[static_cast<std::size_t>(i)]);
      out += buf;
    }
    return out;
  }
  out = m->name;
  if (f.dlc != m->dlc) {
    std::snprintf(buf, sizeof buf, " (DLC %d, DBC says %d)", f.dlc, m->dlc);
    out += buf;
  }
  for (const DecodedValue& v : decode_frame(*m, f)) {
    std::snprintf(buf, sizeof buf, " %s=%.6g", v.signal->name.c_str(), v.value);
    out += buf;
    const auto named = v.signal->values.find(static_cast<std::int64_t>(v.value));
    if (named != v.signal->values.end()) out += "(" + named->second + ")";
    if (!v.signal->unit.empty()) out += " " + v.signal->unit;
  }
  return out;
}

// Lines of standard input in a fixed buffer. A line longer than the buffer comes back in pieces,
// the first marked bad and the rest `continued` (so it counts once): nothing accumulates and the
// caller keeps checking --duration and SIGINT even on /dev/zero, which has no end of line. A NUL
// byte (binary data) makes a line bad too.
class BoundedLineReader {
 public:
  explicit BoundedLineReader(std::FILE* in) : in_(in) {}
  bool next(char (&line)[512], bool& bad, bool& continued) {
    bad = false;
    continued = in_long_line_;
    std::size_t n = 0;
    int c = std::getc(in_);
    if (c == EOF) return false;
    for (; c != EOF && c != '\n'; c = std::getc(in_)) {
      if (c == '\0') bad = true;
      line[n++] = static_cast<char>(c);
      if (n + 1 == sizeof line) {
        line[n] = '\0';
        in_long_line_ = true;
        bad = true;
        return true;
      }
    }
    line[n] = '\0';
    in_long_line_ = false;
    return true;
  }

 private:
  std::FILE* in_;
  bool in_long_line_ = false;
};

bool blank(const char* line) {
  for (; *line != '\0'; ++line) {
    if (*line != ' ' && *line != '\t' && *line != '\r') return false;
  }
  return true;
}

struct Row {
  std::uint64_t count = 0;
  double first_s = 0, last_s = 0;
  std::string text;
};

int monitor(const MonitorArgs& a) {
  std::string error;
  const std::optional<DbcFile> dbc = read_dbc_file(a.dbc, error);
  if (!dbc) {
    std::fprintf(stderr, "strapdown monitor: %s\n", error.c_str());
    return kExitBadInput;
  }
  const bool from_stdin = a.source == "-" || (a.source.empty() && a.can == "-");
  if (!a.source.empty() && a.source != "-") {
    std::fprintf(stderr, "strapdown monitor: the source is '-' (stdin) or --can IFACE\n");
    return kExitBadInput;
  }
  SocketCanPort socket;
  if (!from_stdin) {
    const std::string iface = a.can.empty() ? "vcan0" : a.can;
    if (!socket.open(iface, {}, true, error)) {
      std::fprintf(stderr, "strapdown monitor: %s\n", error.c_str());
      return kExitBadInput;
    }
  }
  const bool table = a.table || isatty(STDOUT_FILENO) != 0;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::map<std::uint32_t, Row> rows;
  const double start_s = mono_s();
  double next_draw_s = start_s;
  std::uint64_t frames = 0, unparsed = 0, line_number = 0, first_unparsed_line = 0;

  auto draw = [&] {
    std::printf("\033[H\033[J%-5s %-8s %7s  %s\n", "ID", "frames", "rate Hz", "decoded (per the DBC)");
    for (const auto& [id, row] : rows) {
      const double span = row.last_s - row.first_s;
      const double rate = (row.count > 1 && span > 0) ? static_cast<double>(row.count - 1) / span : 0.0;
      std::printf("%-5X %-8llu %7.1f  %s\n", id, static_cast<unsigned long long>(row.count), rate, row.text.c_str());
    }
    std::printf("%llu frames, %llu malformed lines\n", static_cast<unsigned long long>(frames),
                static_cast<unsigned long long>(unparsed));
    std::fflush(stdout);
  };
  auto take = [&](const CanFrame& f, double t_s) {
    ++frames;
    const DbcMessage* m = dbc->find(f.id);
    const std::string text = format_values(m, f);
    if (table) {
      Row& row = rows[f.id];
      if (row.count++ == 0) row.first_s = t_s;
      row.last_s = t_s;
      row.text = text;
    } else {
      std::printf("(%.6f) %03X %s\n", t_s, f.id & ~kCanExtendedFlag, text.c_str());
    }
  };

  char line[512];
  BoundedLineReader reader(stdin);
  while (!g_stop.load()) {
    if (a.duration_s > 0 && mono_s() - start_s >= a.duration_s) break;
    if (from_stdin) {
      bool bad = false, continued = false;
      if (!reader.next(line, bad, continued)) break;
      if (continued) continue;
      ++line_number;
      if (!bad && blank(line)) continue;
      CanFrame f;
      if (bad || !parse_candump_line(line, f)) {
        if (unparsed++ == 0) first_unparsed_line = line_number;
        continue;
      }
      take(f, to_seconds(f.timestamp_ns));
    } else {
      CanFrame f;
      bool any = false;
      while (socket.receive(f)) {
        take(f, f.timestamp_ns ? to_seconds(f.timestamp_ns) : mono_s());
        any = true;
      }
      if (!any) usleep(2000);
    }
    if (table && mono_s() >= next_draw_s) {
      draw();
      next_draw_s = mono_s() + 0.2;
    }
  }
  if (table) draw();
  std::fflush(stdout);
  if (from_stdin) {
    if (unparsed == 0) {
      std::fprintf(stderr, "strapdown monitor: %llu frames, no malformed lines\n", static_cast<unsigned long long>(frames));
    } else {
      std::fprintf(stderr, "strapdown monitor: %llu frames, %llu malformed lines (not candump -L lines; the first is line %llu)\n",
                   static_cast<unsigned long long>(frames), static_cast<unsigned long long>(unparsed),
                   static_cast<unsigned long long>(first_unparsed_line));
    }
    if (frames == 0 && unparsed > 0) {
      std::fprintf(stderr, "strapdown monitor: no line of the input was a candump log line: not a CAN log\n");
      return kExitBadInput;
    }
  }
  return kExitOk;
}

}  // namespace

Command add_monitor(CLI::App& app) {
  auto args = std::make_shared<MonitorArgs>();
  CLI::App* sub = app.add_subcommand("monitor", "decode CAN frames per a DBC file (live, or candump -L lines on stdin)");
  sub->add_option("--dbc", args->dbc, "DBC file to decode by (default: the CANaerospace profile's)");
  sub->add_option("--can", args->can, "SocketCAN interface to listen on (default vcan0), or - for stdin");
  sub->add_option("source", args->source, "- : read candump log lines (candump -L) from standard input");
  sub->add_option("--duration", args->duration_s, "seconds to listen (0: until EOF or SIGINT)")->check(finite_in(0.0, 1e9));
  sub->add_flag("--table", args->table, "draw the table even when not on a terminal");
  return [args] { return monitor(*args); };
}

}  // namespace strapdown::cli
