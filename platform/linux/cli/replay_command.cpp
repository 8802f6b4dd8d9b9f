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
  const SensorsCsv csv = read_sensors_csv(a.input, config->attitude.tilt_sensor);
  if (!csv.error.empty()) {
    std::fprintf(stderr, "strapdown replay: %s\n", csv.error.c_str());
    return kExitBadInput;
  }
  // Every window, filter and hold is in seconds, but the input's own rate decides whether the
  // configuration can be honoured (a window must hold enough samples): the rate from the time
  // stamps, not frame.rate_Hz, which describes the live node.
  {
    std::vector<std::int64_t> stamps;
    stamps.reserve(csv.samples.size());
    for (const SensorSample& sample : csv.samples) stamps.push_back(sample.time_ns);
    const double input_rate_Hz = rate_from_time_stamps_Hz(stamps);
    if (stamps.size() >= 2) {
      const std::vector<std::string> problems = rate_errors(*config, input_rate_Hz);
      for (const std::string& p : problems) {
        std::fprintf(stderr, "strapdown replay: config: %s (the input '%s' is sampled at %.6g Hz)\n", p.c_str(),
                     a.input.c_str(), input_rate_Hz);
      }
      if (!problems.empty()) return kExitBadInput;
    }
  }
  std::string error;
  OutputFile out;
  if (!out.open(a.output, error)) {
    std::fprintf(stderr, "strapdown replay: %s\n", error.c_str());
    return kExitBadInput;
  }
  RecordedSamplePort recording(csv.samples);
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
  for (const SensorSample& sample : csv.samples) {
    schedule.set_ns(sample.time_ns);
    node.executive().run_frame(sample.time_ns);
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
  sub->add_option("--input", args->input, "sensors.csv")->required();
  sub->add_option("--output", args->output, "solution.csv to write")->required();
  sub->add_option("--config", args->config, "configuration file (TOML)");
  sub->add_option("--calibration", args->calibration, "calibration store file to apply (strapdown calibrate)");
  args->position.add_to(*sub, "overrides [position]");
  return [args] { return replay(*args); };
}

}  // namespace strapdown::cli
