// strapdown replay: a recorded sensors.csv through the node's own components and executive, at
// the file's own time stamps, as fast as the CPU allows; one solution row per input sample.
#include <cstdio>

#include "topology/node_topology/node_topology.hpp"
#include "platform/linux/file_storage.hpp"
#include "platform/linux/cli/commands.hpp"
#include "platform/linux/cli/position_options.hpp"
#include "platform/linux/cli/progress_bar.hpp"
#include "platform/linux/cli/stop_signals.hpp"
#include "platform/linux/output_file.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "platform/linux/solution_csv_sink.hpp"
#include "platform/linux/tsc_timer.hpp"
#include "platform/sim/sim_clock.hpp"

namespace strapdown::cli {
namespace {

struct ReplayArgs {
  std::string input;
  std::string output;
  std::string config;
  std::string calibration;  // calibration store file; empty: identity (uncalibrated)
  PositionOptions position;
  bool quiet = false;
};

const char* input_name(const std::string& path) { return path == "-" ? "standard input" : path.c_str(); }

int replay(const ReplayArgs& a) {
  const StopSignals stop;
  std::optional<NodeConfig> config = load_config_or_report(a.config);
  if (!config) return kExitBadInput;
  a.position.apply(*config);
  resolve_position_date(*config);
  const std::unique_ptr<GeomagneticModel> model = load_model_or_report(*config, "replay");
  if (!model) return kExitBadInput;
  SensorsCsvReader reader(config->attitude.tilt_sensor);
  if (!reader.open(a.input)) {
    std::fprintf(stderr, "strapdown replay: %s\n", reader.error().c_str());
    return kExitBadInput;
  }
  // Writing the output must not destroy an input: the recording, the configuration, the store.
  for (const std::string* input : {&a.input, &a.config, &a.calibration}) {
    if (!input->empty() && same_regular_file(*input, a.output)) {
      std::fprintf(stderr, "strapdown replay: --output '%s' is the input file '%s': refused (it would be destroyed)\n",
                   a.output.c_str(), input_name(*input));
      return kExitBadInput;
    }
  }
  std::string error;
  OutputFile out;
  if (!out.open(a.output, error)) {
    std::fprintf(stderr, "strapdown replay: %s\n", error.c_str());
    return kExitBadInput;
  }
  // Every window, filter and hold is in seconds, but the input's own rate decides whether the
  // configuration can be honoured (a window must hold enough samples): the rate from the time
  // stamps, not frame.rate_Hz, which describes the live node. The replay streams, so the rate is
  // that of the first kLookahead rows (held, then replayed first): a recording's rate is fixed.
  constexpr std::size_t kLookahead = 256;
  std::vector<SensorSample> head;
  head.reserve(kLookahead);
  SensorSample sample;
  SensorsCsvReader::Status status = SensorsCsvReader::Status::kSample;
  while (head.size() < kLookahead && StopSignals::received() == 0 && (status = reader.next(sample)) == SensorsCsvReader::Status::kSample) {
    head.push_back(sample);
  }
  if (StopSignals::received() == 0 && status != SensorsCsvReader::Status::kError && head.size() >= 2) {
    std::vector<std::int64_t> stamps;
    stamps.reserve(head.size());
    for (const SensorSample& s : head) stamps.push_back(s.time_ns);
    const double input_rate_Hz = rate_from_time_stamps_Hz(stamps);
    const std::vector<std::string> problems = rate_errors(*config, input_rate_Hz);
    for (const std::string& p : problems) {
      std::fprintf(stderr, "strapdown replay: config: %s (the input '%s' is sampled at %.6g Hz)\n", p.c_str(),
                   input_name(a.input), input_rate_Hz);
    }
    if (!problems.empty()) return kExitBadInput;
  }
  // The recording decides whether there is a gyro (its gyro_*_dps columns), not gyro.present:
  // a config written for the live node must not turn a compass-only recording into an AHRS one
  // that has no rates, nor hide the rates a recording has. Said once, when the two disagree.
  if (status != SensorsCsvReader::Status::kError && config->gyro.present && !reader.has_column("gyro_x_dps")) {
    std::fprintf(stderr,
                 "strapdown replay: note: config gyro.present = true, but '%s' has no gyro_x_dps, gyro_y_dps, "
                 "gyro_z_dps columns: replayed compass-only\n",
                 input_name(a.input));
  }
  StreamedSamplePort recording;
  SimClock schedule;
  // The budgets' timer (the schedule is the recording's): the time-stamp counter, the cheapest
  // read there is (platform/linux/tsc_timer.hpp), on every kReplayBudgetTimingEvery-th frame: what is
  // timed is the replaying computer, which reaches no output, and N + 1 reads on every frame
  // would cost as much as the pipeline itself.
  TscTimer timer;
  TopologyPorts ports;
  ports.recording = &recording;
  ports.schedule = &schedule;
  ports.timer = &timer;
  ports.budget_timing_every = kReplayBudgetTimingEvery;
  ports.geomagnetic_model = model.get();
  std::optional<FileStorage> calibration_file;
  std::optional<CalibrationStore> calibration;
  if (!a.calibration.empty()) {
    calibration_file.emplace(a.calibration);
    calibration.emplace(*calibration_file, config->calibration.sensor_id);
    if (!calibration->load()) {
      std::fprintf(stderr, "strapdown replay: %s: no valid calibration (slot A: %s; slot B: %s)\n", a.calibration.c_str(),
                   slot_status_text(calibration->slot(StorageSlot::kA).status),
                   slot_status_text(calibration->slot(StorageSlot::kB).status));
      return kExitBadInput;
    }
    ports.calibration_store = &*calibration;
  }
  NodeTopology node(*config, ports);
  SolutionCsvSink sink(out.get());
  node.add_sink(sink, 1);
  // Row by row: read one sample, run its frame, write its solution. Memory stays that of one row
  // whatever the length of the recording.
  ProgressBar progress("rows", a.quiet);
  const auto fraction = [&]() -> std::optional<double> {
    if (!reader.size_bytes() || *reader.size_bytes() == 0) return std::nullopt;  // a pipe: no total
    return static_cast<double>(reader.bytes_consumed()) / static_cast<double>(*reader.size_bytes());
  };
  auto run_one = [&](const SensorSample& s) {
    recording.offer(s);
    schedule.set_ns(s.time_ns);
    node.executive().run_frame(s.time_ns);
    progress.update(reader.rows(), fraction());
  };
  for (const SensorSample& s : head) {
    if (StopSignals::received() != 0) break;
    run_one(s);
  }
  if (status == SensorsCsvReader::Status::kSample) {
    while (StopSignals::received() == 0 && (status = reader.next(sample)) == SensorsCsvReader::Status::kSample) {
      run_one(sample);
    }
  }
  progress.finish(reader.rows(), fraction());
  // Stopped or failed, the output is abandoned: its temporary goes, nothing is left looking complete.
  if (StopSignals::received() != 0) {
    std::fprintf(stderr, "strapdown replay: stopped by %s after %llu rows (%s line %llu); %s\n",
                 StopSignals::name(StopSignals::received()), static_cast<unsigned long long>(reader.rows()),
                 input_name(a.input), static_cast<unsigned long long>(reader.line()),
                 out.writes_in_place() ? "the rows solved so far were written" : "no output written");
    return kExitBadInput;
  }
  if (status == SensorsCsvReader::Status::kError) {
    std::fprintf(stderr, "strapdown replay: %s: %s\n", input_name(a.input), reader.error().c_str());
    return kExitBadInput;
  }
  if (!out.commit(error)) {
    std::fprintf(stderr, "strapdown replay: %s\n", error.c_str());
    return kExitBadInput;
  }
  // What the gates made of this recording: a gate that holds a real sensor invalid most of the
  // time shows at once (on stderr: the solution may be on stdout). --quiet leaves it out.
  if (!a.quiet) {
    // The headline is what was published (after the AHRS when the recording has a gyro); the
    // gate shares are the compass-only monitor's, which an AHRS rides through.
    const NodeCounters c = node.counters();
    const AccelMonitor::Counters& m = c.monitor;
    const OutputPublisher::Counters& o = c.output;
    const auto pct = [](std::uint64_t part, std::uint64_t whole) {
      return whole == 0 ? 0.0 : 100.0 * static_cast<double>(part) / static_cast<double>(whole);
    };
    std::fprintf(stderr,
                 "strapdown replay: %llu rows; heading invalid %.1f %%, attitude invalid %.1f %% (compass-only gates: "
                 "accel %.1f %%, turn %.1f %%, hold-off %.1f %%)\n",
                 static_cast<unsigned long long>(reader.rows()), pct(o.heading_invalid, o.published),
                 pct(o.attitude_invalid, o.published), pct(m.accel_gate, m.assessed), pct(m.turn_gate, m.assessed),
                 pct(m.held_off, m.assessed));
    const std::string ahrs = ahrs_summary(c.ahrs);
    if (!ahrs.empty()) std::fprintf(stderr, "strapdown replay: %s\n", ahrs.c_str());
  }
  return kExitOk;
}

}  // namespace

Command add_replay(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* sub = app.add_subcommand("replay", "run a recorded sensors.csv through the node, write solution.csv");
  sub->footer(
      "A recording with the columns gyro_x_dps, gyro_y_dps, gyro_z_dps (body FRD, deg/s) carries a rate gyro:\n"
      "it is replayed as an AHRS (heading_mode slaved/free) whatever gyro.present says; one without them\n"
      "is replayed compass-only. Some but not all three columns is an error (exit code 2).");
  sub->add_option("--input", args->input, "sensors.csv ('-': standard input)")->required();
  sub->add_option("--output", args->output, "solution.csv to write ('-': standard output)")->required();
  sub->add_option("--config", args->config, "configuration file (TOML)");
  sub->add_option("--calibration", args->calibration, "calibration store file to apply (strapdown calibrate)");
  args->position.add_to(*sub, "overrides [position]");
  sub->add_flag("--quiet", args->quiet, "no progress bar on a terminal");
  return [args] { return replay(*args); };
}

}  // namespace strapdown::cli
