// strapdown swing: the installer's compass swing. At each of 8 or 12 headings of a compass rose
// the installer confirms the aircraft stands on the line (a terminal prompt, or one answer per
// line from --answers FILE / standard input so a script can drive it); the node averages its
// heading while at rest (refused and asked again when it is not: moving, in flight), fits the
// five deviation coefficients (libraries/compass_swing), prints the deviation card (text, and PNG
// and PDF on request: libraries/deviation_card) and commits the coefficients to the calibration
// store, where the node applies them. Sensors as `run`: the built-in simulator or a recording.
// With --can IFACE --node N the same procedure runs on a node over CAN (calibrate_can_client):
// the node averages its own heading and fits and stores the coefficients; this side guides and
// prints the card.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <memory>
#include <optional>
#include <unistd.h>
#include <vector>

#include "components/calibration_store/calibration_store.hpp"
#include "interfaces/flags.hpp"
#include "libraries/compass_swing/compass_swing.hpp"
#include "libraries/deviation_card/deviation_card.hpp"
#include "libraries/motion_gates/motion_gates.hpp"
#include "platform/linux/cli/calibrate_can_client.hpp"
#include "platform/linux/cli/commands.hpp"
#include "platform/linux/cli/sim_options.hpp"
#include "platform/linux/cli/stop_signals.hpp"
#include "platform/linux/file_storage.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "platform/sim/sim_clock.hpp"
#include "platform/sim/sim_sensor_port.hpp"
#include "topology/node_topology/node_topology.hpp"

namespace strapdown::cli {
namespace {

struct SwingArgs {
  std::string sensors = "sim";
  std::string calibration;   // store file; empty: the config's paths.calibration_file
  std::string config;
  std::string answers;       // FILE, or '-' / empty: standard input
  int points = 12;
  double average_s = 5.0;
  double rest_timeout_s = 60.0;
  int max_tries = 3;
  double max_residual_deg = 1.0;
  std::string card_png;
  std::string card_pdf;
  bool no_store = false;
  std::string can;               // a node over CAN on this interface (empty: this process's node)
  int node = 0;
  double answer_timeout_s = 1.0;
  SimOptions sim;
};

// The stored calibration with its deviation cleared: the swing measures the compass as it would
// read without a swing (a re-swing replaces the coefficients, it does not add to them).
class FixedCalibration final : public CalibrationSource {
 public:
  explicit FixedCalibration(const Calibration& table) : table_(table) { table_.deviation = {}; }
  const Calibration& active() const override { return table_; }

 private:
  Calibration table_;
};

class LatestSolution final : public SolutionSinkPort {
 public:
  void publish(const AttitudeSolution& solution, const NodeStatus& /*status*/) override {
    latest = solution;
    fresh = true;
  }
  AttitudeSolution latest{};
  bool fresh = false;
};

// Where the node's solutions come from during the swing.
class SwingSource {
 public:
  virtual ~SwingSource() = default;
  // The aircraft now stands at this magnetic heading (the simulator puts it there; a recording
  // was made that way, so its next rest after some movement is taken).
  virtual void place(double magnetic_deg) = 0;
  // The next frame's solution; false at the end of the data (or an error: error() says).
  virtual bool next(AttitudeSolution& out) = 0;
  virtual bool must_move_first() const { return false; }
  virtual std::string error() const { return {}; }
};

class SimSource final : public SwingSource {
 public:
  SimSource(const NodeConfig& config, const sim::ProfileOptions& profile, const CalibrationSource& calibration)
      : config_(config), profile_(profile), calibration_(calibration) {}
  void place(double magnetic_deg) override {
    // A fresh node at the heading: the simulated aircraft is towed there and stopped.
    node_.reset();
    sensor_.reset();
    sim::ProfileOptions p = profile_;
    // The rose's lines are magnetic; the simulated aircraft's heading is true.
    p.heading_deg = magnetic_deg + config_.sim.declination_deg;
    p.seed = config_.sim.seed + placements_++;
    trajectory_.emplace(p);
    clock_.set_ns(0);
    sensor_.emplace(config_, *trajectory_, clock_);
    TopologyPorts ports;
    ports.sensor = &*sensor_;
    ports.schedule = &clock_;
    ports.timer = &timer_;
    ports.calibration = &calibration_;
    node_.emplace(config_, ports);
    node_->add_sink(latest_, 1);
  }
  bool next(AttitudeSolution& out) override {
    latest_.fresh = false;
    node_->executive().run_realtime(1);
    out = latest_.latest;
    return latest_.fresh;
  }

 private:
  NodeConfig config_;
  sim::ProfileOptions profile_;
  const CalibrationSource& calibration_;
  std::uint32_t placements_ = 0;
  SimClock clock_;
  SimClock timer_;
  std::optional<sim::Trajectory> trajectory_;
  std::optional<sim::SimSensorPort> sensor_;
  LatestSolution latest_;
  std::optional<NodeTopology> node_;
};

class RecordingSource final : public SwingSource {
 public:
  RecordingSource(const NodeConfig& config, SensorsCsvReader& reader, const CalibrationSource& calibration)
      : reader_(reader) {
    TopologyPorts ports;
    ports.recording = &port_;
    ports.schedule = &schedule_;
    ports.timer = &timer_;
    ports.calibration = &calibration;
    node_.emplace(config, ports);
    node_->add_sink(latest_, 1);
  }
  void place(double /*magnetic_deg*/) override { move_first_ = placed_++ > 0; }
  bool must_move_first() const override { return move_first_; }
  bool next(AttitudeSolution& out) override {
    SensorSample s;
    status_ = reader_.next(s);
    if (status_ != SensorsCsvReader::Status::kSample) return false;
    port_.offer(s);
    schedule_.set_ns(s.time_ns);
    latest_.fresh = false;
    node_->executive().run_frame(s.time_ns);
    out = latest_.latest;
    return true;
  }
  std::string error() const override {
    return status_ == SensorsCsvReader::Status::kError ? reader_.error() : std::string("the recording ended");
  }

 private:
  SensorsCsvReader& reader_;
  StreamedSamplePort port_;
  SimClock schedule_;
  SimClock timer_;
  LatestSolution latest_;
  std::optional<NodeTopology> node_;
  int placed_ = 0;
  bool move_first_ = false;
  SensorsCsvReader::Status status_ = SensorsCsvReader::Status::kSample;
};

std::string why_not_at_rest(const AttitudeSolution& s) {
  std::string why;
  for (const FlagName& f : kFlagNames) {
    constexpr FlagWord kMoving = flag::kAccelGate | flag::kTurnGate | flag::kHoldOff | flag::kNoSample | flag::kMagFaults |
                                 flag::kAccFaults | flag::kPitchLimit;
    if ((s.flags & f.bit & kMoving) != 0) why += (why.empty() ? "" : ", ") + std::string(f.name);
  }
  char rates[120];
  std::snprintf(rates, sizeof rates, "%sheading rate %.1f deg/s, |a| %.3f g", why.empty() ? "" : "; ", s.heading_rate_deg_s,
                s.acc_g.norm());
  return why + rates + (s.heading_valid ? "" : ", heading not valid");
}

struct Measurement {
  enum class Outcome { kOk, kRefused, kEnded } outcome = Outcome::kEnded;
  double indicated_deg = 0.0;
  double spread_deg = 0.0;  // rms about the mean
  std::string why;
  // The rose line as the point holds it (over CAN: to the request's 0.01 deg), for the card.
  std::optional<double> magnetic_deg;
};

// Waits for the node to be at rest with a valid heading, then averages average_s of it (a
// circular mean); any movement restarts the window. Not at rest for rest_timeout_s: refused.
// Both in the solutions' own time, so a recording at any rate means the same seconds.
Measurement measure(SwingSource& source, const MotionGates& gates, bool specific_force, double average_s, double timeout_s) {
  Measurement m;
  bool moved = !source.must_move_first();
  double sum_sin = 0, sum_cos = 0;
  std::vector<double> headings;
  AttitudeSolution s;
  std::string last_why = "no solution yet";
  bool started = false, resting = false;
  TimeNs point_start_ns = 0, rest_start_ns = 0;
  while (true) {
    if (StopSignals::received() != 0 || !source.next(s)) {
      m.why = source.error();
      return m;
    }
    const bool rest = gates.at_rest(s, specific_force) && s.heading_valid;
    if (!moved) {  // a recording: wait for the turn to the next heading before taking a rest
      moved = !rest;
      continue;
    }
    if (!started) {
      started = true;
      point_start_ns = s.time_ns;
    }
    if (!rest) {
      last_why = why_not_at_rest(s);
      headings.clear();
      sum_sin = sum_cos = 0;
      resting = false;
      if (to_seconds(s.time_ns - point_start_ns) >= timeout_s) break;
      continue;
    }
    if (!resting) {
      resting = true;
      rest_start_ns = s.time_ns;
    }
    headings.push_back(s.heading_mag_deg);
    sum_sin += std::sin(deg_to_rad(s.heading_mag_deg));
    sum_cos += std::cos(deg_to_rad(s.heading_mag_deg));
    // average_s of samples: from the first to the last plus one sample's spacing.
    const double span_s = to_seconds(s.time_ns - rest_start_ns) * static_cast<double>(headings.size()) /
                          std::max<double>(1.0, static_cast<double>(headings.size() - 1));
    if (headings.size() >= 2 && span_s >= average_s) {
      m.outcome = Measurement::Outcome::kOk;
      m.indicated_deg = wrap_360(rad_to_deg(std::atan2(sum_sin, sum_cos)));
      double sq = 0;
      for (double h : headings) sq += wrap_180(h - m.indicated_deg) * wrap_180(h - m.indicated_deg);
      m.spread_deg = std::sqrt(sq / static_cast<double>(headings.size()));
      return m;
    }
    if (to_seconds(s.time_ns - point_start_ns) >= timeout_s) break;
  }
  m.outcome = Measurement::Outcome::kRefused;
  char why[300];
  std::snprintf(why, sizeof why, "not at rest for %.1f s within %.0f s (moving or in flight: %s)", average_s, timeout_s,
                last_why.c_str());
  m.why = why;
  return m;
}

struct Answer {
  enum class Kind { kHeading, kSkip, kRedo, kQuit, kEnd, kBad } kind = Kind::kEnd;
  double heading_deg = 0.0;
  std::string text;
};

Answer read_answer(std::FILE* in, double proposed_deg, long& line_number) {
  Answer a;
  char buffer[256];
  while (true) {
    if (std::fgets(buffer, sizeof buffer, in) == nullptr) return a;  // kEnd
    ++line_number;
    std::string line(buffer);
    const auto first = line.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && line[first] == '#') continue;  // a comment line is no answer
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    std::size_t start = 0;
    while (start < line.size() && std::isspace(static_cast<unsigned char>(line[start]))) ++start;
    line.erase(0, start);
    for (char& c : line) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    a.text = line;
    if (line.empty() || line == "ok" || line == "y" || line == "yes") {
      a.kind = Answer::Kind::kHeading;
      a.heading_deg = proposed_deg;
      return a;
    }
    const bool skip = line == "skip", redo = line == "redo", quit = line == "quit" || line == "q";
    if (skip || redo || quit) {
      a.kind = skip ? Answer::Kind::kSkip : redo ? Answer::Kind::kRedo : Answer::Kind::kQuit;
      return a;
    }
    char* end = nullptr;
    const double h = std::strtod(line.c_str(), &end);
    if (end != line.c_str() && *end == '\0' && std::isfinite(h) && h >= 0.0 && h <= 360.0) {
      a.kind = Answer::Kind::kHeading;
      a.heading_deg = wrap_360(h);
      return a;
    }
    a.kind = Answer::Kind::kBad;
    return a;
  }
}

// Where the points are measured and the result stored: this process's node, or one over CAN.
class SwingBench {
 public:
  virtual ~SwingBench() = default;
  virtual Measurement measure(double magnetic_deg) = 0;
  virtual void drop_last() {}
  // The fewest points the bench fits beyond the fit's own rule (a node over CAN wants 8).
  virtual std::size_t min_points() const { return 0; }
  virtual int store(const SwingFit& fit, std::int64_t now_unix_s) = 0;  // exit code
};

class LocalBench final : public SwingBench {
 public:
  LocalBench(SwingSource& source, const NodeConfig& config, double average_s, double rest_timeout_s)
      : source_(source), gates_(config.monitor), specific_force_(config.attitude.tilt_sensor != TiltSensorKind::kTwoAxis),
        average_s_(average_s), rest_timeout_s_(rest_timeout_s) {}
  Measurement measure(double magnetic_deg) override {
    source_.place(magnetic_deg);
    return strapdown::cli::measure(source_, gates_, specific_force_, average_s_, rest_timeout_s_);
  }
  int store(const SwingFit& fit, std::int64_t now_unix_s) override { return store_fn(fit, now_unix_s); }
  std::function<int(const SwingFit&, std::int64_t)> store_fn;

 private:
  SwingSource& source_;
  MotionGates gates_;
  bool specific_force_;
  double average_s_, rest_timeout_s_;
};

class CanBench final : public SwingBench {
 public:
  explicit CanBench(CanSwingClient& client) : client_(client) {}
  Measurement measure(double magnetic_deg) override {
    // The request carries the line to 0.01 deg in [0, 360): the card's points are the node's.
    double line_deg = std::round(magnetic_deg * 100.0) / 100.0;
    if (line_deg >= 360.0) line_deg -= 360.0;
    const CanSwingPoint p = client_.point(line_deg, [] { return StopSignals::received() != 0; });
    Measurement m;
    m.why = p.why;
    m.indicated_deg = p.indicated_deg;
    m.spread_deg = p.spread_deg;
    m.magnetic_deg = line_deg;
    m.outcome = p.outcome == CanSwingPoint::Outcome::kOk        ? Measurement::Outcome::kOk
                : p.outcome == CanSwingPoint::Outcome::kRefused ? Measurement::Outcome::kRefused
                                                                : Measurement::Outcome::kEnded;
    return m;
  }
  void drop_last() override { client_.drop_last(); }
  std::size_t min_points() const override { return cal_service::kMinSwingPoints; }
  int store(const SwingFit& /*fit*/, std::int64_t /*now*/) override { return client_.store(); }

 private:
  CanSwingClient& client_;
};

int guided_swing(const SwingArgs& a, SwingBench& bench, const std::string& card_title, const char* what);

int swing_over_can(const SwingArgs& a) {
  const StopSignals stop;
  if (a.node <= 0) {
    std::fprintf(stderr, "strapdown swing: --can needs --node N (the node to swing)\n");
    return kExitBadInput;
  }
  CanSwingRequest r;
  r.interface = a.can;
  r.node_id = a.node;
  r.average_s = a.average_s;
  r.answer_timeout_s = a.answer_timeout_s;
  CanSwingClient client(r);
  std::string error;
  if (!client.open(error)) {
    std::fprintf(stderr, "strapdown swing: %s\n", error.c_str());
    return kExitBadInput;
  }
  if (const int started = client.start(); started != kExitOk) return started;
  CanBench bench(client);
  char what[64];
  std::snprintf(what, sizeof what, "node %d on %s", a.node, a.can.c_str());
  const int code = guided_swing(a, bench, std::string(what), what);
  return code;  // the client's destructor aborts an unfinished session
}

int swing(const SwingArgs& a) {
  if (!a.can.empty()) return swing_over_can(a);
  const StopSignals stop;
  std::optional<NodeConfig> config = load_config_or_report(a.config);
  if (!config) return kExitBadInput;
  a.sim.apply(*config);
  const std::string store_path = a.calibration.empty() ? config->paths.calibration_file : a.calibration;
  FileStorage storage(store_path);
  CalibrationStore store(storage, config->calibration.sensor_id);
  if (!store.load()) {
    std::fprintf(stderr,
                 "strapdown swing: no valid calibration in %s (slot A: %s; slot B: %s): calibrate first (strapdown "
                 "calibrate), then swing\n",
                 store_path.c_str(), slot_status_text(store.slot(StorageSlot::kA).status),
                 slot_status_text(store.slot(StorageSlot::kB).status));
    return kExitBadInput;
  }
  const CalibrationRecord base = store.active_record();
  const FixedCalibration measuring(base.table);

  std::optional<SensorsCsvReader> reader;
  std::unique_ptr<SwingSource> source;
  if (a.sensors == "sim" || a.sensors.rfind("sim:", 0) == 0) {
    sim::ProfileOptions profile = a.sim.profile_options();
    profile.kind = sim::ProfileKind::kStatic;
    if (a.sensors != "sim") {
      const auto kind = sim::profile_from_name(a.sensors.substr(4));
      if (!kind) {
        std::fprintf(stderr, "strapdown swing: unknown simulator profile '%s'\n", a.sensors.substr(4).c_str());
        return kExitBadInput;
      }
      profile.kind = *kind;
    }
    source = std::make_unique<SimSource>(*config, profile, measuring);
  } else if (a.sensors.rfind("replay:", 0) == 0) {
    reader.emplace(config->attitude.tilt_sensor);
    if (!reader->open(a.sensors.substr(7))) {
      std::fprintf(stderr, "strapdown swing: %s\n", reader->error().c_str());
      return kExitBadInput;
    }
    source = std::make_unique<RecordingSource>(*config, *reader, measuring);
  } else {
    std::fprintf(stderr, "strapdown swing: --sensors must be sim, sim:PROFILE or replay:FILE (got '%s')\n", a.sensors.c_str());
    return kExitBadInput;
  }

  LocalBench bench(*source, *config, a.average_s, a.rest_timeout_s);
  bench.store_fn = [&](const SwingFit& fit, std::int64_t now) {
    CalibrationRecord record = base;
    record.table.deviation = fit.coefficients;
    record.swing_made_unix_s = now;
    record.swing_points = static_cast<std::uint32_t>(fit.points);
    record.swing_rms_residual_deg = fit.rms_residual_deg;
    record.swing_max_residual_deg = fit.max_residual_deg;
    const CommitResult committed = store.commit(record);
    if (committed != CommitResult::kOk) {
      std::fprintf(stderr, "strapdown swing: %s: %s (%s)\n", store_path.c_str(), commit_result_text(committed),
                   storage.last_error().c_str());
      return kExitBadInput;
    }
    store.run(FrameContext{});
    std::printf("ACCEPTED: deviation coefficients written to %s slot %c, sequence %u\n", store_path.c_str(),
                slot_letter(store.active_slot()), store.active_sequence());
    return kExitOk;
  };
  char what[300];
  std::snprintf(what, sizeof what, "calibration %s slot %c", store_path.c_str(), slot_letter(store.active_slot()));
  return guided_swing(a, bench, "sensor " + config->calibration.sensor_id, what);
}

int guided_swing(const SwingArgs& a, SwingBench& bench, const std::string& card_title, const char* what) {
  std::FILE* in = stdin;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> answers_file(nullptr, std::fclose);
  if (!a.answers.empty() && a.answers != "-") {
    answers_file.reset(std::fopen(a.answers.c_str(), "r"));
    if (!answers_file) {
      std::fprintf(stderr, "strapdown swing: cannot read --answers '%s'\n", a.answers.c_str());
      return kExitBadInput;
    }
    in = answers_file.get();
  }
  const bool interactive = in == stdin && ::isatty(::fileno(stdin)) != 0;
  const char* answers_name = in == stdin ? "standard input" : a.answers.c_str();

  const auto count = static_cast<std::size_t>(a.points);
  CompassSwing swing;
  std::vector<std::size_t> taken_at;  // the proposal each point answered (for "redo")
  long line_number = 0;
  std::printf("compass swing: %zu headings, %.0f s averaged at rest at each; %s\n", count, a.average_s, what);
  for (std::size_t i = 0; i < count;) {
    const double proposed = CompassSwing::proposed_heading_deg(i, count);
    int refusals = 0;
    bool next_point = false;
    while (!next_point) {
      if (interactive) {
        std::fprintf(stderr,
                     "heading %zu of %zu: stand the aircraft on the rose's %03.0f line (magnetic), still, engine as in "
                     "flight.\n  Enter = at %03.0f; or the heading of the line used; skip; redo (the previous point); quit > ",
                     i + 1, count, proposed, proposed);
        std::fflush(stderr);
      }
      const Answer answer = read_answer(in, proposed, line_number);
      switch (answer.kind) {
        case Answer::Kind::kEnd:
          std::fprintf(stderr, "strapdown swing: %s ended after %zu of %zu headings; nothing stored\n", answers_name,
                       swing.size(), count);
          return kExitBadInput;
        case Answer::Kind::kQuit:
          std::fprintf(stderr, "strapdown swing: stopped by the installer after %zu headings; nothing stored\n", swing.size());
          return kExitRejected;
        case Answer::Kind::kBad:
          if (interactive) {
            std::fprintf(stderr, "  '%s' is not a heading (0-360), skip, redo or quit\n", answer.text.c_str());
            continue;
          }
          std::fprintf(stderr, "strapdown swing: %s line %ld: '%s' is not a heading (0-360), ok, skip, redo or quit\n",
                       answers_name, line_number, answer.text.c_str());
          return kExitBadInput;
        case Answer::Kind::kSkip:
          std::printf("heading %03.0f: skipped\n", proposed);
          ++i;
          next_point = true;
          continue;
        case Answer::Kind::kRedo:
          if (taken_at.empty()) {
            std::printf("redo: no heading taken yet\n");
            continue;
          }
          swing.drop_last();
          bench.drop_last();
          i = taken_at.back();
          taken_at.pop_back();
          std::printf("redo: heading %03.0f dropped, asked again\n", CompassSwing::proposed_heading_deg(i, count));
          next_point = true;
          continue;
        case Answer::Kind::kHeading:
          break;
      }
      const Measurement m = bench.measure(answer.heading_deg);
      if (StopSignals::received() != 0) {
        std::fprintf(stderr, "strapdown swing: stopped by %s; nothing stored\n", StopSignals::name(StopSignals::received()));
        return kExitBadInput;
      }
      if (m.outcome == Measurement::Outcome::kEnded) {
        std::fprintf(stderr, "strapdown swing: %s at heading %03.0f (%zu of %zu headings taken); nothing stored\n",
                     m.why.c_str(), answer.heading_deg, swing.size(), count);
        return kExitBadInput;
      }
      if (m.outcome == Measurement::Outcome::kRefused) {
        ++refusals;
        std::printf("REFUSED heading %03.0f: %s\n", answer.heading_deg, m.why.c_str());
        if (refusals >= a.max_tries) {
          std::fprintf(stderr, "strapdown swing: heading %03.0f refused %d times (%s); nothing stored\n", answer.heading_deg,
                       refusals, m.why.c_str());
          return kExitRejected;
        }
        continue;
      }
      swing.add({m.magnetic_deg.value_or(answer.heading_deg), m.indicated_deg});
      taken_at.push_back(i);
      std::printf("heading %03.0f: indicated %7.2f, deviation %+.2f deg (spread %.2f deg)\n", answer.heading_deg,
                  m.indicated_deg, wrap_180(m.indicated_deg - answer.heading_deg), m.spread_deg);
      ++i;
      next_point = true;
    }
  }
  if (swing.size() < bench.min_points()) {
    std::printf("REJECTED: %zu headings taken: the node fits a swing of at least %zu\n", swing.size(), bench.min_points());
    std::fprintf(stderr, "strapdown swing: rejected: %zu headings < %zu\n", swing.size(), bench.min_points());
    return kExitRejected;
  }
  const SwingFit fit = swing.fit();
  if (!fit.ok) {
    std::printf("REJECTED: %s\n", fit.reason.c_str());
    std::fprintf(stderr, "strapdown swing: rejected: %s\n", fit.reason.c_str());
    return kExitRejected;
  }
  if (fit.max_residual_deg > a.max_residual_deg) {
    std::printf("REJECTED: residual after correction %.2f deg exceeds %.2f deg: the deviation is not of the A-E kind "
                "(calibrate the iron again, check for a moving magnetic item)\n",
                fit.max_residual_deg, a.max_residual_deg);
    std::fprintf(stderr, "strapdown swing: rejected: residual %.2f deg > --max-residual-deg %.2f\n", fit.max_residual_deg,
                 a.max_residual_deg);
    return kExitRejected;
  }
  const auto now = static_cast<std::int64_t>(std::time(nullptr));
  char when[32] = "";
  const std::time_t tt = static_cast<std::time_t>(now);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%MZ", &tm);
  const DeviationCard card(swing, fit, card_title + ", swung " + when);
  std::fputs(card.text().c_str(), stdout);
  std::string error;
  if (!a.card_png.empty() && !card.write_png(a.card_png, error)) {
    std::fprintf(stderr, "strapdown swing: %s\n", error.c_str());
    return kExitBadInput;
  }
  if (!a.card_pdf.empty() && !card.write_pdf(a.card_pdf, error)) {
    std::fprintf(stderr, "strapdown swing: %s\n", error.c_str());
    return kExitBadInput;
  }
  if (a.no_store) {
    std::printf("not stored (--no-store)\n");
    return kExitOk;
  }
  return bench.store(fit, now);
}

}  // namespace

Command add_swing(CLI::App& app) {
  auto args = std::make_shared<SwingArgs>();
  CLI::App* sub = app.add_subcommand("swing", "the installer's compass swing: headings confirmed on a compass rose, the "
                                              "A-E deviation fitted, stored and printed as a deviation card");
  sub->footer(
      "Answers, one per heading (a terminal prompts; otherwise read from --answers or standard input):\n"
      "  empty or 'ok': the aircraft stands on the proposed heading; a number: on that heading instead;\n"
      "  'skip'; 'redo' (drop the previous heading and ask it again); 'quit' (nothing stored, exit 1).\n"
      "A heading is refused while the node is not at rest (moving, in flight) and asked again.\n"
      "Exit 0: stored; 1: refused, rejected or quit; 2: bad input (arguments, answers, files).");
  sub->add_option("--sensors", args->sensors,
                  "sim (the simulator, stopped at each heading), sim:PROFILE (e.g. sim:swing: never still) or replay:FILE");
  sub->add_option("--calibration", args->calibration, "calibration store file (default: the config's paths.calibration_file)");
  sub->add_option("--config", args->config, "configuration file (TOML)");
  sub->add_option("--answers", args->answers, "file of answers, one per line ('-': standard input)");
  sub->add_option("--points", args->points, "headings round the rose: 8 (every 45 deg) or 12 (every 30 deg)")
      ->check(CLI::IsMember({8, 12}));
  sub->add_option("--average-s", args->average_s, "seconds of heading averaged at rest at each heading")
      ->check(finite_in(0.1, 600.0));
  sub->add_option("--rest-timeout-s", args->rest_timeout_s, "not at rest this long: the heading is refused (with --can: the node's own 60 s)")
      ->check(finite_in(1.0, 3600.0));
  sub->add_option("--max-tries", args->max_tries, "refusals of one heading before the swing gives up")
      ->check(CLI::Range(1, 100));
  sub->add_option("--max-residual-deg", args->max_residual_deg, "reject the fit when a residual after correction exceeds this")
      ->check(finite_in(0.01, 20.0));
  sub->add_option("--card-png", args->card_png, "write the deviation card as PNG");
  sub->add_option("--card-pdf", args->card_pdf, "write the deviation card as PDF");
  sub->add_flag("--no-store", args->no_store, "fit and print the card, leave the calibration store as it is");
  sub->add_option("--can", args->can, "swing the node on this SocketCAN interface (e.g. can0, vcan0): it averages and stores")
      ->excludes(sub->get_option("--sensors"))
      ->excludes(sub->get_option("--calibration"));
  sub->add_option("--node", args->node, "with --can: the node ID to swing")->check(CLI::Range(1, 255));
  sub->add_option("--answer-timeout-s", args->answer_timeout_s, "with --can: how long to wait for each answer (default 1)")
      ->check(finite_in(0.05, 60.0));
  args->sim.add_to(*sub);
  return [args] { return swing(*args); };
}

}  // namespace strapdown::cli
