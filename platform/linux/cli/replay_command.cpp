// strapdown replay: a recorded sensors.csv through the node's own components and executive, at
// the file's own time stamps, as fast as the CPU allows; one solution row per input sample.
#include <cstdio>

#include "topology/node_topology/node_topology.hpp"
#include "platform/linux/file_storage.hpp"
#include "platform/linux/cli/commands.hpp"
#include "platform/linux/cli/position_options.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/linux/output_file.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "platform/linux/solution_csv_sink.hpp"
#include "platform/sim/sim_clock.hpp"

namespace strapdown::cli {
namespace {

struct ReplayArgs {
  std::string input;
  std::string output;
  std::string config;
  std::string calibration;  // calibration store file; empty: identity (uncalibrated)
  PositionOptions position;
};

int replay(const ReplayArgs& a) {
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
  // Every window, filter and hold is in seconds, but the input's own rate decides whether the
  // configuration can be honoured (a window must hold enough samples): the rate from the time
  // stamps, not frame.rate_Hz, which describes the live node. The replay streams, so the rate is
  // that of the first kLookahead rows (held, then replayed first): a recording's rate is fixed.
  constexpr std::size_t kLookahead = 256;
  std::vector<SensorSample> head;
  head.reserve(kLookahead);
  SensorSample sample;
  SensorsCsvReader::Status status = SensorsCsvReader::Status::kSample;
  while (head.size() < kLookahead && (status = reader.next(sample)) == SensorsCsvReader::Status::kSample) {
    head.push_back(sample);
  }
  if (status != SensorsCsvReader::Status::kError && head.size() >= 2) {
    std::vector<std::int64_t> stamps;
    stamps.reserve(head.size());
    for (const SensorSample& s : head) stamps.push_back(s.time_ns);
    const double input_rate_Hz = rate_from_time_stamps_Hz(stamps);
    const std::vector<std::string> problems = rate_errors(*config, input_rate_Hz);
    for (const std::string& p : problems) {
      std::fprintf(stderr, "strapdown replay: config: %s (the input '%s' is sampled at %.6g Hz)\n", p.c_str(),
                   a.input.c_str(), input_rate_Hz);
    }
    if (!problems.empty()) return kExitBadInput;
  }
  std::string error;
  OutputFile out;
  if (!out.open(a.output, error)) {
    std::fprintf(stderr, "strapdown replay: %s\n", error.c_str());
    return kExitBadInput;
  }
  StreamedSamplePort recording;
  SimClock schedule;
  MonotonicClock timer;
  TopologyPorts ports;
  ports.recording = &recording;
  ports.schedule = &schedule;
  ports.timer = &timer;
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
  auto run_one = [&](const SensorSample& s) {
    recording.offer(s);
    schedule.set_ns(s.time_ns);
    node.executive().run_frame(s.time_ns);
  };
  for (const SensorSample& s : head) run_one(s);
  if (status == SensorsCsvReader::Status::kSample) {
    while ((status = reader.next(sample)) == SensorsCsvReader::Status::kSample) run_one(sample);
  }
  if (status == SensorsCsvReader::Status::kError) {
    // The output is abandoned: its temporary file goes, nothing is left looking complete.
    std::fprintf(stderr, "strapdown replay: %s: %s\n", a.input == "-" ? "standard input" : a.input.c_str(),
                 reader.error().c_str());
    return kExitBadInput;
  }
  if (!out.commit(error)) {
    std::fprintf(stderr, "strapdown replay: %s\n", error.c_str());
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace

Command add_replay(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* sub = app.add_subcommand("replay", "run a recorded sensors.csv through the node, write solution.csv");
  sub->add_option("--input", args->input, "sensors.csv ('-': standard input)")->required();
  sub->add_option("--output", args->output, "solution.csv to write ('-': standard output)")->required();
  sub->add_option("--config", args->config, "configuration file (TOML)");
  sub->add_option("--calibration", args->calibration, "calibration store file to apply (strapdown calibrate)");
  args->position.add_to(*sub, "overrides [position]");
  return [args] { return replay(*args); };
}

}  // namespace strapdown::cli
