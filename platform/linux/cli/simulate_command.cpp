// strapdown simulate: a trajectory through the simulated sensor head, the set/reset sequencer and
// acquisition -- the same chain as the node -- written as sensors.csv (physical units).
#include <cstdio>

#include "interfaces/frames.hpp"
#include "platform/linux/cli/commands.hpp"
#include "platform/linux/cli/number_checks.hpp"
#include "platform/linux/cli/position_options.hpp"
#include "platform/linux/cli/sim_options.hpp"
#include "platform/linux/cli/progress_bar.hpp"
#include "platform/linux/cli/stop_signals.hpp"
#include "platform/linux/output_file.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "platform/linux/text_line.hpp"
#include "platform/sim/sim_clock.hpp"
#include "platform/sim/sim_sensor_port.hpp"
#include "topology/sensor_chain/sensor_chain.hpp"

namespace strapdown::cli {
namespace {

struct SimulateArgs {
  std::string profile_name;
  double duration_s = 60.0;
  double rate_Hz = 100.0;
  std::string output;
  std::string truth;
  std::string config;
  SimOptions sim;
  PositionOptions position;            // given: the Earth field comes from the geomagnetic model
  std::vector<double> disturbance_mG;  // a ferrous object / a current: added field, body FRD
  double disturbance_from_s = 0.0;     // ... from this time on
  bool quiet = false;
};

// The simulated Earth field from the same model the node uses, at the flight's place and date.
bool set_field_from_model(const SimulateArgs& a, NodeConfig& config) {
  a.position.apply(config);
  resolve_position_date(config);
  const std::unique_ptr<GeomagneticModel> model = load_model_or_report(config, "simulate");
  if (!model) return false;
  simulate_field_at_position(*model, config);
  return true;
}

int simulate(const SimulateArgs& a) {
  const StopSignals stop;
  const auto kind = sim::profile_from_name(a.profile_name);
  if (!kind) {
    std::fprintf(stderr, "strapdown simulate: unknown profile '%s'\n", a.profile_name.c_str());
    return kExitBadInput;
  }
  std::optional<NodeConfig> loaded = load_config_or_report(a.config);
  if (!loaded) return kExitBadInput;
  NodeConfig config = *loaded;
  config.frame.rate_Hz = a.rate_Hz;
  a.sim.apply(config);
  if (a.position.has_position() && !set_field_from_model(a, config)) return kExitBadInput;
  sim::ProfileOptions profile = a.sim.profile_options();
  profile.kind = *kind;
  profile.seed = config.sim.seed;

  const sim::Trajectory trajectory(profile);
  SimClock clock;
  sim::SimSensorPort sensor(config, trajectory, clock);
  SensorChain chain(config, sensor, clock);

  if (!a.truth.empty() && same_output(a.output, a.truth)) {
    std::fprintf(stderr, "strapdown simulate: --output '%s' and --truth '%s' are the same file: refused\n",
                 a.output.c_str(), a.truth.c_str());
    return kExitBadInput;
  }
  for (const std::string* written : {&a.output, &a.truth}) {
    if (!written->empty() && !a.config.empty() && same_regular_file(a.config, *written)) {
      std::fprintf(stderr, "strapdown simulate: '%s' is the configuration file: refused (it would be destroyed)\n",
                   written->c_str());
      return kExitBadInput;
    }
  }
  std::string error;
  OutputFile out;
  OutputFile truth;
  if (!out.open(a.output, error) || (!a.truth.empty() && !truth.open(a.truth, error))) {
    std::fprintf(stderr, "strapdown simulate: %s\n", error.c_str());
    return kExitBadInput;
  }
  // The gyro columns only when a gyro is fitted: a file without them replays compass-only.
  SensorsCsvWriter writer(out.get(), config.gyro.present);
  TextLine truth_line;
  if (truth.get() != nullptr) {
    std::fputs("time_s,heading_deg,pitch_deg,roll_deg,turn_rate_deg_s,acc_norm_g,heading_mag_deg,heading_true_deg,"
               "declination_deg\n",
               truth.get());
  }
  const Eigen::Vector3d field = sensor.field_ned_G();
  const double declination_deg = rad_to_deg(std::atan2(field.y(), field.x()));
  const auto frames = static_cast<std::uint64_t>(std::llround(a.duration_s * a.rate_Hz));
  if (frames == 0) {
    std::fprintf(stderr, "strapdown simulate: --duration %g s at --rate %g Hz is no sample at all\n", a.duration_s,
                 a.rate_Hz);
    return kExitBadInput;
  }
  ProgressBar progress("frames", a.quiet);
  std::uint64_t i = 0;
  for (; i < frames && StopSignals::received() == 0; ++i) {
    progress.update(i, static_cast<double>(i) / static_cast<double>(frames));
    const TimeNs frame_ns = static_cast<TimeNs>(std::llround(static_cast<double>(i) * 1e9 / a.rate_Hz));
    clock.set_ns(frame_ns);
    if (!a.disturbance_mG.empty() && to_seconds(frame_ns) >= a.disturbance_from_s) {
      sensor.faults().extra_field_G = 1e-3 * Eigen::Vector3d(a.disturbance_mG[0], a.disturbance_mG[1], a.disturbance_mG[2]);
    }
    const FrameContext frame{i, frame_ns, 1.0 / a.rate_Hz};
    SensorSample sample;
    if (!chain.step(frame, sample)) continue;
    writer.write(sample);
    if (truth.get() != nullptr) {
      const sim::VehicleState s = trajectory.at(to_seconds(sample.time_ns));
      // The trajectory's heading is the true heading of the body.
      // The digits of "%.9f,%.12f,%.12f,%.12f,%.9f,%.9f,%.12f,%.12f,%.9f", through to_chars.
      truth_line.seconds_ns(sample.time_ns);
      const std::pair<double, int> fields[] = {{s.heading_deg, 12},
                                               {s.pitch_deg, 12},
                                               {s.roll_deg, 12},
                                               {s.turn_rate_deg_s, 9},
                                               {s.specific_force_body_g.norm(), 9},
                                               {wrap_360(s.heading_deg - declination_deg), 12},
                                               {s.heading_deg, 12},
                                               {declination_deg, 9}};
      for (const auto& [value, decimals] : fields) {
        truth_line.character(',');
        truth_line.fixed(value, decimals);
      }
      truth_line.write_line(truth.get());
    }
  }
  progress.finish(i, static_cast<double>(i) / static_cast<double>(frames));
  if (StopSignals::received() != 0) {
    std::fprintf(stderr, "strapdown simulate: stopped by %s after %llu of %llu frames (%.3f s); %s\n",
                 StopSignals::name(StopSignals::received()), static_cast<unsigned long long>(i),
                 static_cast<unsigned long long>(frames), static_cast<double>(i) / a.rate_Hz,
                 out.writes_in_place() || truth.writes_in_place()
                     ? "the rows sent to standard output or a device stay there, no file written"
                     : "no output written");
    return kExitBadInput;
  }
  // Both files complete before either appears: a failed --truth keeps no --output.
  const bool has_truth = truth.get() != nullptr;
  if (!out.finish(error) || (has_truth && !truth.finish(error)) || (has_truth && !truth.publish(error)) ||
      !out.publish(error)) {
    std::fprintf(stderr, "strapdown simulate: %s\n", error.c_str());
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace

Command add_simulate(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* sub = app.add_subcommand("simulate", "simulate a flight and write sensors.csv (physical units)");
  sub->add_option("--profile", args->profile_name, "static | swing | tilt-sweep | turn | cruise | tumble | orientations24 | climb | takeoff")->required();
  sub->add_option("--duration", args->duration_s, "seconds")->check(positive_up_to(1e7));
  sub->add_option("--rate", args->rate_Hz, "samples per second")->check(finite_in(1.0, 1000.0));
  sub->add_option("--output", args->output, "sensors.csv to write ('-': standard output)")->required();
  sub->add_option("--truth", args->truth, "truth.csv to write (true attitude; '-': standard output)");
  sub->add_option("--config", args->config, "configuration file (TOML)");
  args->sim.add_to(*sub);
  args->position.add_to(*sub, "the Earth field from the geomagnetic model; overrides --dip-deg, --field-G");
  sub->add_option("--disturbance-mG", args->disturbance_mG, "X,Y,Z: a field added in body axes (a ferrous object), mG")
      ->expected(3)
      ->delimiter(',');
  sub->add_option("--disturbance-from-s", args->disturbance_from_s, "time the disturbance appears, s (default 0)")
      ->check(finite_in(0.0, 1e7));
  sub->add_flag("--quiet", args->quiet, "no progress bar on a terminal");
  return [args] { return simulate(*args); };
}

}  // namespace strapdown::cli
