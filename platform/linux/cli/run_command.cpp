// strapdown run: the node's main job. Sensors from the simulator (the built-in flight) or a
// recording played in real time; the frame schedule on CLOCK_MONOTONIC; the live line on a TTY.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <sys/resource.h>
#include <unistd.h>

#include "topology/node_topology/node_topology.hpp"
#include "platform/linux/cli/can_options.hpp"
#include "platform/linux/cli/commands.hpp"
#include "platform/linux/cli/number_checks.hpp"
#include "platform/linux/cli/position_options.hpp"
#include "platform/linux/cli/real_sensors.hpp"
#include "platform/linux/cli/sim_options.hpp"
#include "platform/linux/console_sink.hpp"
#include "platform/linux/file_storage.hpp"
#include "platform/linux/bridge_sensor_port/bridge_sensor_port.hpp"
#include "platform/linux/gpio_strap/gpio_strap.hpp"
#include "platform/linux/iio_sensor_port/iio_sensor_port.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/linux/realtime.hpp"
#include "platform/linux/systemd_notifier.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "platform/sim/sim_sensor_port.hpp"

namespace strapdown::cli {
namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

// The simulator's clock must be the node's clock (so the trajectory time is the frame time), but
// offset to start at zero.
class OffsetClock final : public ClockPort {
 public:
  explicit OffsetClock(ClockPort& base) : base_(base), start_ns_(base.now_ns()) {}
  TimeNs now_ns() override { return base_.now_ns() - start_ns_; }
  void sleep_until_ns(TimeNs t_ns) override { base_.sleep_until_ns(t_ns + start_ns_); }

 private:
  ClockPort& base_;
  TimeNs start_ns_;
};

// Plays a recording at its own time stamps against the node's clock, streamed row by row (one
// row of look-ahead). A bad row stops the node: what follows it cannot be trusted.
class RealTimeRecordingPort final : public PhysicalSamplePort {
 public:
  RealTimeRecordingPort(SensorsCsvReader& reader, ClockPort& clock, std::atomic<bool>& stop)
      : reader_(reader), clock_(clock), stop_(stop), start_ns_(clock.now_ns()) {
    advance();
    first_ns_ = have_next_ ? next_.time_ns : 0;
  }
  bool read(SensorSample& out) override {
    const TimeNs now_ns = clock_.now_ns() - start_ns_ + first_ns_;
    bool have = false;
    while (have_next_ && next_.time_ns <= now_ns) {
      out = next_;
      have = true;
      advance();
    }
    return have;
  }
  bool failed() const { return status_ == SensorsCsvReader::Status::kError; }

 private:
  void advance() {
    status_ = reader_.next(next_);
    have_next_ = status_ == SensorsCsvReader::Status::kSample;
    if (failed()) stop_.store(true);
  }

  SensorsCsvReader& reader_;
  ClockPort& clock_;
  std::atomic<bool>& stop_;
  TimeNs start_ns_;
  TimeNs first_ns_ = 0;
  SensorSample next_;
  bool have_next_ = false;
  SensorsCsvReader::Status status_ = SensorsCsvReader::Status::kEnd;
};

struct RunArgs {
  std::string config;
  std::string sensors;  // empty: sensors.source (default sim:turn)
  std::string sysfs_root;  // empty: iio.sysfs_root
  double duration_s = 0.0;  // 0 = until stopped
  SimOptions sim;
  PositionOptions position;
  CanOptions can;
  std::string calibration;  // empty: paths.calibration_file
};

int run(const RunArgs& a) {
  std::optional<NodeConfig> loaded = load_config_or_report(a.config);
  if (!loaded) return kExitBadInput;
  NodeConfig config = *loaded;
  if (!a.sysfs_root.empty()) config.iio.sysfs_root = a.sysfs_root;
  const std::string sensors = a.sensors.empty() ? config.sensors.source : a.sensors;
  a.sim.apply(config);
  a.position.apply(config);
  a.can.apply(config);
  resolve_position_date(config);
  const std::unique_ptr<GeomagneticModel> model = load_model_or_report(config, "run");
  if (!model) return kExitBadInput;
  if (config.position.source == PositionSource::kConfig) simulate_field_at_position(*model, config);

  MonotonicClock monotonic;
  OffsetClock clock(monotonic);
  TopologyPorts ports;
  ports.schedule = &clock;
  ports.timer = &monotonic;
  ports.geomagnetic_model = model.get();

  std::optional<sim::Trajectory> trajectory;
  std::optional<sim::SimSensorPort> sim_sensor;
  std::optional<SensorsCsvReader> recording;
  std::optional<RealTimeRecordingPort> replay_port;
  std::optional<IioSensorPort> iio_port;
  GpioStrap strap;
  std::optional<BridgeSensorPort> bridge_port;
  if (sensors.rfind("sim:", 0) == 0) {
    const auto kind = sim::profile_from_name(sensors.substr(4));
    if (!kind) {
      std::fprintf(stderr, "strapdown run: unknown simulator profile '%s'\n", sensors.substr(4).c_str());
      return kExitBadInput;
    }
    sim::ProfileOptions profile = a.sim.profile_options();
    profile.kind = *kind;
    profile.seed = config.sim.seed;
    trajectory.emplace(profile);
    sim_sensor.emplace(config, *trajectory, clock);
    ports.sensor = &*sim_sensor;
  } else if (sensors.rfind("replay:", 0) == 0) {
    recording.emplace(config.attitude.tilt_sensor);
    if (!recording->open(sensors.substr(7))) {
      std::fprintf(stderr, "strapdown run: %s\n", recording->error().c_str());
      return kExitBadInput;
    }
    replay_port.emplace(*recording, clock, g_stop);
    if (replay_port->failed()) {
      std::fprintf(stderr, "strapdown run: %s: %s\n", sensors.substr(7).c_str(), recording->error().c_str());
      return kExitBadInput;
    }
    ports.recording = &*replay_port;
  } else if (sensors.rfind("iio:", 0) == 0) {
    // Real sensors: the chips' drivers have done their offset handling, so the samples are
    // physical, like a recording's (no set/reset stage).
    std::string spec_error;
    const std::optional<IioSensorsSpec> spec = parse_iio_sensors(sensors.substr(4), spec_error);
    if (!spec) {
      std::fprintf(stderr, "strapdown run: %s\n", spec_error.c_str());
      return kExitBadInput;
    }
    iio_port.emplace(config, clock);
    if (!open_iio_sensors(*iio_port, *spec, "run")) return kExitBadInput;
    config.gyro.present = iio_port->has_gyro();
    ports.recording = &*iio_port;
  } else if (sensors.rfind("bridge:", 0) == 0) {
    // The note's circuit: the set/reset sequencer pulses the real strap line and reads the real
    // ADC, as it does the simulator's.
    std::string spec_error;
    const std::optional<BridgeSensorsSpec> spec = parse_bridge_sensors(sensors.substr(7), config.bridge, spec_error);
    if (!spec) {
      std::fprintf(stderr, "strapdown run: %s\n", spec_error.c_str());
      return kExitBadInput;
    }
    bridge_port.emplace(config, clock, strap);
    if (!open_bridge_sensors(*bridge_port, strap, *spec, "run")) return kExitBadInput;
    config.gyro.present = bridge_port->has_gyro();
    ports.sensor = &*bridge_port;
  } else {
    std::fprintf(stderr, "strapdown run: --sensors must be sim:PROFILE, replay:FILE, iio:MAG,ACC[,GYRO] or "
                         "bridge:ADC[,STRAP][;iio:ACC[,GYRO]]\n");
    return kExitBadInput;
  }

  // The calibration store: loaded now, swapped between frames after a commit (calibration over
  // CAN writes it from its worker thread).
  FileStorage calibration_file(a.calibration.empty() ? config.paths.calibration_file : a.calibration);
  CalibrationStore calibration(calibration_file, config.calibration.sensor_id);
  if (calibration.load()) {
    std::fprintf(stderr, "strapdown run: calibration %s slot %c, sequence %u\n", calibration_file.path().c_str(),
                 slot_letter(calibration.active_slot()), calibration.active_sequence());
  } else {
    std::fprintf(stderr, "strapdown run: no valid calibration in %s (slot A: %s; slot B: %s): uncalibrated\n",
                 calibration_file.path().c_str(), slot_status_text(calibration.slot(StorageSlot::kA).status),
                 slot_status_text(calibration.slot(StorageSlot::kB).status));
  }
  ports.calibration_store = &calibration;

  // Run as a systemd service: READY and the watchdog keep-alives come from a task in the loop.
  SystemdNotifier notifier;
  if (notifier.supervised()) {
    ports.service = &notifier;
    std::fprintf(stderr, "strapdown run: supervised by systemd, keep-alive every %.2f s\n",
                 to_seconds(notifier.keep_alive_interval_ns()));
  }

  // The CAN side: every frame to the bus (or a log), GPS/UTC from it (CANaerospace: the
  // configured position until the first fix), calibration over CAN committing to the store.
  ports.can.output_divisor = 1;
  ports.can.gps_position = true;
  ports.can.measure_latency = true;
  // A TAS on the bus is this aircraft's only when the sensors are live ones.
  ports.can.airspeed_to_ahrs = iio_port.has_value() || bridge_port.has_value();
  CanNode can_node;
  std::string can_error;
  if (!can_node.open(a.can, config, NodeTopology::can_receive_ids(config, ports.can), can_error)) {
    std::fprintf(stderr, "strapdown run: %s\n", can_error.c_str());
    return kExitBadInput;
  }
  ports.can.port = can_node.port();

  NodeTopology node(config, ports);
  const bool tty = isatty(STDOUT_FILENO) != 0;
  ConsoleSink console(stdout, tty);
  // The live line at 5 Hz on a terminal, 1 Hz into a log.
  const int console_divisor = std::max(1, static_cast<int>(config.frame.rate_Hz / (tty ? 5.0 : 1.0)));
  node.add_sink(console, console_divisor);
  std::fprintf(stderr, "strapdown run: CAN %s\n", can_node.where());
  // This node's share of the bus at the configured bit rate: a warning, not a refusal (the
  // other nodes, and what the bus can take, are the installer's to know).
  if (const CanPublisher* publisher = node.can_publisher(); publisher != nullptr) {
    const can::BusLoad load =
        published_bus_load(publisher->profile(), node.executive().period_ns() * ports.can.output_divisor,
                           config.gyro.present);
    const double bitrate = config.can.bitrate_bps;
    if (load.percent_worst(bitrate) > config.can.max_bus_share_pct) {
      std::fprintf(stderr,
                   "strapdown run: warning: this node's %.0f frames/s take %.1f %% of a %.0f kbit/s bus with "
                   "worst-case bit stuffing (%.1f %% nominal), more than can.max_bus_share_pct = %g %%\n",
                   load.frames_per_s, load.percent_worst(bitrate), bitrate / 1000.0, load.percent_nominal(bitrate),
                   config.can.max_bus_share_pct);
    }
  }

  // Every terminating signal ends the loop at a frame boundary and the summary is written; SIGHUP
  // too (a closed terminal or a service manager's reload must not lose the summary).
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGHUP, on_signal);  // a closed terminal or a service reload: stop and summarise too
  // Real time last: everything that allocates or opens files is done, so the locked, pinned,
  // high-priority process is the loop alone.
  RealtimeSettings realtime;
  realtime.fifo_priority = config.realtime.fifo_priority;
  realtime.cpu_affinity = config.realtime.cpu_affinity;
  realtime.lock_memory = config.realtime.lock_memory;
  realtime.prefault_stack_kB = static_cast<std::uint32_t>(config.realtime.prefault_stack_kB);
  const RealtimeOutcome rt = apply_realtime(realtime);
  for (const std::string& line : rt.applied) std::fprintf(stderr, "strapdown run: real time: %s\n", line.c_str());
  for (const std::string& line : rt.refused) std::fprintf(stderr, "strapdown run: real time refused: %s\n", line.c_str());
  // --duration is time on the node's clock, not a frame count: a run that was stopped or starved
  // still ends on time (the frames it could not run are the outages in the summary).
  const TimeNs started_ns = monotonic.now_ns();
  const TimeNs end_ns = a.duration_s > 0.0 ? clock.now_ns() + static_cast<TimeNs>(std::llround(a.duration_s * 1e9)) : 0;
  node.executive().run_realtime(0, &g_stop, end_ns);
  notifier.stopping();
  if (tty) std::fputc('\n', stdout);
  const CyclicExecutive& e = node.executive();
  std::printf("strapdown run: %llu frames, %u overruns, %u late frames\n",
              static_cast<unsigned long long>(e.frame_count()), e.overrun_count(), e.frame_late_count());
  // Stalls (stopped, starved, suspended) are invisible in the frame count; this is the silence a
  // CAN consumer saw.
  std::printf("  outages: %u, longest %.1f ms (no frame for more than two periods); clock jumps: %u\n",
              e.outage_count(), 1e-6 * static_cast<double>(e.longest_outage_ns()), e.clock_jump_count());
  // How much of the run each gate held invalid: a gate that never lets the installed sensor
  // through (vibration, a noisy part) shows here at the first run, not in flight.
  const NodeCounters counters = node.counters();
  const auto pct = [](std::uint64_t part, std::uint64_t whole) {
    return whole == 0 ? 0.0 : 100.0 * static_cast<double>(part) / static_cast<double>(whole);
  };
  // The headline is what was published (after the AHRS, when a gyro is fitted); the gate shares
  // are the compass-only monitor's, which an AHRS rides through.
  const OutputPublisher::Counters& o = counters.output;
  const AccelMonitor::Counters& m = counters.monitor;
  std::printf("  published: heading invalid %.1f %%, attitude invalid %.1f %%; compass-only gates: accel %.1f %%, "
              "turn %.1f %%, hold-off %.1f %% of %llu solutions\n",
              pct(o.heading_invalid, o.published), pct(o.attitude_invalid, o.published), pct(m.accel_gate, m.assessed),
              pct(m.turn_gate, m.assessed), pct(m.held_off, m.assessed), static_cast<unsigned long long>(m.assessed));
  const std::string ahrs = ahrs_summary(counters.ahrs);
  if (!ahrs.empty()) std::printf("  %s\n", ahrs.c_str());
  std::printf("  output: %llu frames published, %llu without a new solution (sent invalid)\n",
              static_cast<unsigned long long>(counters.output.published),
              static_cast<unsigned long long>(counters.output.stale));
  for (std::size_t i = 0; i < e.task_count(); ++i) {
    const TaskStats& t = e.stats(i);
    std::printf("  %-20s budget %8.1f us  max %8.1f us  mean %8.1f us  overruns %u\n", std::string(t.name).c_str(),
                t.budget_us, t.max_us, t.timed_runs > 0 ? t.total_us / static_cast<double>(t.timed_runs) : 0.0,
                t.overruns);
  }
  // Flushed before the summary so the last buffered lines' fate is in it too.
  const std::uint32_t log_lines_lost = can_node.finish_log();
  can_node.report(stdout, node);
  if (log_lines_lost > 0) {
    std::printf("  CAN log: %u frames not written (%s): the log is incomplete\n", log_lines_lost,
                can_node.log_error().c_str());
  }
  if (const ServiceHeartbeat* h = node.heartbeat()) {
    std::printf("  systemd: READY sent %u, keep-alives %u, send errors %u\n", h->counters().ready_sent,
                h->counters().keep_alives_sent, notifier.send_errors());
  }
  if (!rt.applied.empty() || !rt.refused.empty()) {
    std::printf("  real time: %zu applied, %zu refused%s\n", rt.applied.size(), rt.refused.size(),
                rt.refused.empty() ? "" : " (see the start-up messages)");
  }
  // CPU and memory of the whole process (getrusage), for docs/performance.md.
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double cpu_s = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  const double wall_s = to_seconds(monotonic.now_ns() - started_ns);
  long rss_pages = 0;
  if (std::FILE* statm = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(statm, "%*d %ld", &rss_pages) != 1) rss_pages = 0;
    std::fclose(statm);
  }
  std::printf("  resources: CPU %.3f s in %.1f s wall (%.2f %% of one core), resident %ld kB now, %ld kB peak\n",
              cpu_s, wall_s, wall_s > 0 ? 100.0 * cpu_s / wall_s : 0.0, rss_pages * (sysconf(_SC_PAGESIZE) / 1024),
              usage.ru_maxrss);
  if (iio_port) {
    const IioSensorPort::Counters& c = iio_port->counters();
    std::printf("  IIO sensors: read errors %u (sensor-frames without data), devices lost %u, reopen attempts %u, "
                "reopened %u (under another iio:deviceN %u); triggered buffer: frames without a scan %u, "
                "scans reused %u\n",
                c.read_errors, c.devices_lost, c.reopen_attempts, c.reopened, c.renumbered, c.no_new_scan,
                c.repeated_scans);
    // Each sensor's read on its own (sysfs pread()s or its share of the buffer's drain).
    const char* roles[3] = {"MAG", "ACC", "GYRO"};
    const IioSensorPort::Role role_of[3] = {IioSensorPort::Role::kMag, IioSensorPort::Role::kAcc,
                                            IioSensorPort::Role::kGyro};
    std::printf("  IIO read time a frame (mean):");
    for (int i = 0; i < 3; ++i) {
      if (i == 0 && !iio_port->has_mag()) continue;
      if (i == 2 && !iio_port->has_gyro()) continue;
      std::printf(" %s %.1f us (%s)", roles[i],
                  c.frames > 0 ? static_cast<double>(c.read_ns_total[i]) * 1e-3 / static_cast<double>(c.frames) : 0.0,
                  iio_port->buffered(role_of[i]) ? "buffer" : "sysfs");
    }
    std::printf("\n");
  }
  if (bridge_port) {
    const BridgeSensorPort::Counters& c = bridge_port->counters();
    const GpioStrap::Counters& p = strap.counters();
    std::printf("  bridge: conversions %u, ADC read errors %u, tilt read errors %u, ADC lost %u, reopen attempts %u, "
                "reopened %u (under another iio:deviceN %u), clamped %u\n",
                c.conversions, c.adc_read_errors, c.tilt_read_errors, c.adc_lost, c.adc_reopen_attempts,
                c.adc_reopened, c.adc_renumbered, c.clamped);
    std::printf("  strap: SET pulses %u, RESET pulses %u, write errors %u; set/reset cycles %u, strap faults %u, "
                "ADC faults %u\n",
                p.set_pulses, p.reset_pulses, p.write_errors, counters.sequencer.cycle_count,
                counters.sequencer.strap_fault_count, counters.sequencer.adc_fault_count);
    const Eigen::Vector3d v = bridge_port->last_volts();
    std::printf("  bridge: last ADC volts %.4f %.4f %.4f V", v[0], v[1], v[2]);
    if (const SetResetSequencer* sequencer = node.sequencer(); sequencer != nullptr && sequencer->offset_known()) {
      const Eigen::Vector3d o = sequencer->tracked_offset_mG();
      std::printf("; set/reset offset %.1f %.1f %.1f mG", o[0], o[1], o[2]);
    }
    std::printf("\n");
  }
  if (replay_port && replay_port->failed()) {
    std::fprintf(stderr, "strapdown run: %s: %s (the node stopped there)\n", sensors.substr(7).c_str(),
                 recording->error().c_str());
    return kExitBadInput;
  }
  if (log_lines_lost > 0) {
    std::fprintf(stderr, "strapdown run: the CAN log lost %u frames (%s); exit code %d\n", log_lines_lost,
                 can_node.log_error().c_str(), kExitOutputLost);
    return kExitOutputLost;
  }
  return kExitOk;
}

}  // namespace

Command add_run(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* sub = app.add_subcommand("run", "run the node (default: the built-in simulated flight)");
  sub->add_option("--config", args->config, "configuration file (TOML)");
  sub->add_option("--sensors", args->sensors, "sim:PROFILE (static, swing, tilt-sweep, turn, cruise, tumble), replay:FILE, iio:MAG,ACC[,GYRO] "
                  "(IIO device names, NAME@BUS-ADDRESS, iio:deviceN or paths) or bridge:ADC[,STRAP][;iio:ACC[,GYRO]] "
                  "(the note's circuit: MR bridges on an IIO ADC, the strap on a GPIO line CHIP:LINE or "
                  "CHIP:SET_LINE/RESET_LINE; [bridge]); docs/hardware.md; default sensors.source");
  sub->add_option("--sysfs-root", args->sysfs_root, "sysfs mount point for iio: (default iio.sysfs_root, /sys)");
  sub->add_option("--duration", args->duration_s, "seconds to run (0: until SIGINT/SIGTERM)")->check(finite_in(0.0, 1e9));
  args->sim.add_to(*sub);
  args->position.add_to(*sub, "overrides [position]; sim sensors get the model's field there");
  args->can.add_to(*sub);
  sub->add_option("--calibration", args->calibration,
                  "calibration store file to load (and to commit to over CAN); default: paths.calibration_file");
  return [args] { return run(*args); };
}

}  // namespace strapdown::cli
