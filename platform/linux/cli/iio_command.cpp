// strapdown iio list: every IIO device, what it offers and whether the node can use it.
// strapdown record: IIO sensors, or the note's circuit through the node's set/reset sequencer, into
// a sensors.csv in the replay contract (docs/hardware.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <dirent.h>
#include <optional>
#include <sstream>

#include "platform/linux/cli/commands.hpp"
#include "platform/linux/cli/number_checks.hpp"
#include "platform/linux/cli/real_sensors.hpp"
#include "platform/linux/cli/stop_signals.hpp"
#include "platform/linux/bridge_sensor_port/bridge_sensor_port.hpp"
#include "platform/linux/gpio_strap/gpio_strap.hpp"
#include "platform/linux/iio_sensor_port/iio_sensor_port.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "platform/linux/output_file.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "topology/sensor_chain/sensor_chain.hpp"

namespace strapdown::cli {
namespace {

struct IioListArgs {
  std::string config;
  std::string sysfs_root;  // empty: iio.sysfs_root
};

std::string matrix_line(const Eigen::Matrix3d& m) {
  std::ostringstream out;
  for (int r = 0; r < 3; ++r) out << (r == 0 ? "" : "; ") << m(r, 0) << ", " << m(r, 1) << ", " << m(r, 2);
  return out.str();
}

int iio_list(const IioListArgs& a) {
  std::optional<NodeConfig> config = load_config_or_report(a.config);
  if (!config) return kExitBadInput;
  const std::string root = a.sysfs_root.empty() ? config->iio.sysfs_root : a.sysfs_root;
  std::string error;
  const std::vector<IioDeviceInfo> devices = list_iio_devices(root, error);
  if (!error.empty()) {
    std::fprintf(stderr, "strapdown iio list: %s\n", error.c_str());
    return kExitBadInput;
  }
  if (devices.empty()) {
    std::printf("no IIO devices in %s (a kernel without IIO, or no sensor driver bound)\n",
                iio_devices_folder(root).c_str());
    return kExitOk;
  }
  struct Kind {
    const char* type;
    const char* role;
    const char* unit;
  };
  const Kind kinds[] = {{"magn", "MAG", "G"}, {"accel", "ACC", "m/s^2"}, {"anglvel", "GYRO", "rad/s"}};
  for (const IioDeviceInfo& d : devices) {
    std::printf("%s  %s", d.id.c_str(), d.name.empty() ? "(no name)" : d.name.c_str());
    if (!d.bus_address.empty()) std::printf("  at %s", d.bus_address.c_str());
    std::printf("\n  path %s\n", d.real_path.c_str());
    std::string roles;
    for (const Kind& k : kinds) {
      IioVectorChannel channel;
      std::string channel_error;
      if (!describe_iio_channel(d, k.type, channel, channel_error)) {
        std::printf("  %s: unusable: %s\n", k.type, channel_error.c_str());
        continue;
      }
      if (!channel.present) continue;
      std::printf("  %s x, y, z: scale %g, %g, %g %s/LSB", k.type, channel.scale[0], channel.scale[1],
                  channel.scale[2], k.unit);
      if (channel.quirk_factor != 1.0) std::printf(" (used x %g: %s)", channel.quirk_factor, channel.quirk.c_str());
      std::printf(", offset %g, %g, %g\n", channel.offset[0], channel.offset[1], channel.offset[2]);
      std::printf("    mount matrix %s (%s)\n", matrix_line(channel.mount).c_str(),
                  channel.mount_file.empty() ? "none given: identity" : channel.mount_file.c_str());
      roles += (roles.empty() ? "" : ", ") + std::string(k.role);
    }
    // Voltage channels: the bridge circuit's ADC (bridge:ADC; [bridge] x/y/z_channel name them).
    std::vector<std::string> voltages;
    if (DIR* dir = ::opendir(d.path.c_str())) {
      while (const dirent* e = ::readdir(dir)) {
        const std::string file = e->d_name;
        const std::string prefix = "in_voltage", suffix = "_raw";
        if (file.size() > prefix.size() + suffix.size() && file.rfind(prefix, 0) == 0 &&
            file.compare(file.size() - suffix.size(), suffix.size(), suffix) == 0) {
          voltages.push_back(file.substr(3, file.size() - 3 - suffix.size()));
        }
      }
      ::closedir(dir);
    }
    std::sort(voltages.begin(), voltages.end());
    if (!voltages.empty()) {
      std::printf("  voltage channels:");
      int scaled = 0;  // the bridge port turns a channel into volts only with a scale
      for (const std::string& v : voltages) {
        double scale = 0.0;
        const bool own = iio_read_number((d.path + "/in_" + v + "_scale").c_str(), scale) == 0;
        if (!own && iio_read_number((d.path + "/in_voltage_scale").c_str(), scale) != 0) {
          std::printf(" %s (no scale)", v.c_str());
        } else {
          std::printf(" %s (%g mV/LSB)", v.c_str(), scale);
          ++scaled;
        }
      }
      std::printf("\n");
      // Three bridges, three channels.
      if (scaled >= 3) roles += (roles.empty() ? "" : ", ") + std::string("bridge ADC");
    }
    std::printf("  usable as: %s\n", roles.empty() ? "nothing (no magn, accel or anglvel x/y/z channels, nor three "
                                                     "voltage channels with a scale)"
                                                   : roles.c_str());
  }
  return kExitOk;
}

struct RecordArgs {
  std::string config;
  std::string sensors;  // empty: sensors.source
  std::string output;
  double duration_s = 0.0;
  std::string sysfs_root;
};

int record(const RecordArgs& a) {
  const StopSignals stop;
  std::optional<NodeConfig> loaded = load_config_or_report(a.config);
  if (!loaded) return kExitBadInput;
  NodeConfig config = *loaded;
  if (!a.sysfs_root.empty()) config.iio.sysfs_root = a.sysfs_root;
  const std::string sensors = a.sensors.empty() ? config.sensors.source : a.sensors;
  const bool iio = sensors.rfind("iio:", 0) == 0;
  const bool bridge = sensors.rfind("bridge:", 0) == 0;
  if (!iio && !bridge) {
    std::fprintf(stderr, "strapdown record: --sensors must be iio:MAG,ACC[,GYRO] or bridge:ADC[,STRAP][;iio:ACC[,GYRO]] "
                 "(not '%s'); a simulated flight is recorded by `strapdown simulate`\n", sensors.c_str());
    return kExitBadInput;
  }
  std::string error;
  std::optional<IioSensorsSpec> spec;
  std::optional<BridgeSensorsSpec> bridge_spec;
  if (iio) {
    spec = parse_iio_sensors(sensors.substr(4), error);
  } else {
    bridge_spec = parse_bridge_sensors(sensors.substr(7), config.bridge, error);
  }
  if (!spec && !bridge_spec) {
    std::fprintf(stderr, "strapdown record: %s\n", error.c_str());
    return kExitBadInput;
  }
  if (!a.config.empty() && same_regular_file(a.config, a.output)) {
    std::fprintf(stderr, "strapdown record: '%s' is the configuration file: refused (it would be destroyed)\n",
                 a.output.c_str());
    return kExitBadInput;
  }
  const auto frames = static_cast<std::uint64_t>(std::llround(a.duration_s * config.frame.rate_Hz));
  if (frames == 0) {
    std::fprintf(stderr, "strapdown record: --duration %g s at frame.rate_Hz %g is no sample at all\n", a.duration_s,
                 config.frame.rate_Hz);
    return kExitBadInput;
  }
  MonotonicClock clock;
  std::optional<IioSensorPort> iio_port;
  GpioStrap strap;
  std::optional<BridgeSensorPort> bridge_port;
  std::optional<SensorChain> chain;
  bool with_gyro = false;
  if (iio) {
    iio_port.emplace(config, clock);
    if (!open_iio_sensors(*iio_port, *spec, "record")) return kExitBadInput;
    with_gyro = iio_port->has_gyro();
  } else {
    // The note's circuit: the bridges' SET and RESET readings mean nothing alone (each carries
    // the bridge's offset); the node's own sequencer and acquisition turn them into the field,
    // as in `run`, so the file holds what `run` would have fed attitude_heading.
    bridge_port.emplace(config, clock, strap);
    if (!open_bridge_sensors(*bridge_port, strap, *bridge_spec, "record")) return kExitBadInput;
    with_gyro = bridge_port->has_gyro();
    config.gyro.present = with_gyro;
    chain.emplace(config, *bridge_port, clock);
  }
  OutputFile out;
  if (!out.open(a.output, error)) {
    std::fprintf(stderr, "strapdown record: %s\n", error.c_str());
    return kExitBadInput;
  }
  SensorsCsvWriter writer(out.get(), with_gyro);
  // At the node's frame rate on CLOCK_MONOTONIC, time stamped from the first read: what `run`
  // would have seen, replayable as it was.
  const double period_s = 1.0 / config.frame.rate_Hz;
  const TimeNs period_ns = from_seconds(period_s);
  const TimeNs start_ns = clock.now_ns();
  std::uint64_t i = 0;
  std::uint64_t written = 0;
  for (; i < frames && StopSignals::received() == 0; ++i) {
    const TimeNs frame_ns = start_ns + static_cast<TimeNs>(i) * period_ns;
    clock.sleep_until_ns(frame_ns);
    SensorSample sample;
    if (iio_port) {
      iio_port->read(sample);
    } else if (!chain->step_for_recording(FrameContext{i, frame_ns, period_s}, sample)) {
      continue;  // acquisition always publishes; kept for the contract of step()
    }
    sample.time_ns -= start_ns;
    writer.write(sample);
    ++written;
  }
  if (iio_port) {
    const IioSensorPort::Counters& c = iio_port->counters();
    std::fprintf(stderr, "strapdown record: %llu samples; read errors %u, devices lost %u, reopened %u (under another "
                 "iio:deviceN %u)\n",
                 static_cast<unsigned long long>(written), c.read_errors, c.devices_lost, c.reopened, c.renumbered);
  } else {
    const BridgeSensorPort::Counters& c = bridge_port->counters();
    const SetResetSequencer::Counters& q = chain->sequencer().counters();
    std::fprintf(stderr,
                 "strapdown record: %llu samples; set/reset cycles %u, strap faults %u, ADC faults %u; ADC lost %u, "
                 "reopened %u, clamped %u; SET pulses %u, RESET pulses %u\n",
                 static_cast<unsigned long long>(written), q.cycle_count, q.strap_fault_count, q.adc_fault_count,
                 c.adc_lost, c.adc_reopened, c.clamped, strap.counters().set_pulses, strap.counters().reset_pulses);
  }
  if (StopSignals::received() != 0) {
    std::fprintf(stderr, "strapdown record: stopped by %s after %llu of %llu samples; %s\n",
                 StopSignals::name(StopSignals::received()), static_cast<unsigned long long>(i),
                 static_cast<unsigned long long>(frames),
                 out.writes_in_place() ? "the rows sent to standard output or a device stay there" : "no output written");
    return kExitBadInput;
  }
  if (!out.commit(error)) {
    std::fprintf(stderr, "strapdown record: %s\n", error.c_str());
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace

Command add_iio(CLI::App& app) {
  auto args = std::make_shared<IioListArgs>();
  CLI::App* sub = app.add_subcommand("iio", "Linux IIO sensors: `strapdown iio list`");
  sub->require_subcommand(1);
  CLI::App* list = sub->add_subcommand("list", "every IIO device, its channels, scales, mount matrix, and its use");
  list->add_option("--config", args->config, "configuration file (TOML): iio.sysfs_root");
  list->add_option("--sysfs-root", args->sysfs_root, "sysfs mount point (default iio.sysfs_root, /sys)");
  return [args] { return iio_list(*args); };
}

Command add_record(CLI::App& app) {
  auto args = std::make_shared<RecordArgs>();
  CLI::App* sub = app.add_subcommand("record", "record IIO sensors or the note's circuit into sensors.csv (the replay contract)");
  sub->add_option("--config", args->config, "configuration file (TOML)");
  sub->add_option("--sensors", args->sensors,
                  "iio:MAG,ACC[,GYRO] or bridge:ADC[,STRAP][;iio:ACC[,GYRO]] (the note's circuit, through the node's "
                  "set/reset sequencer; [bridge]) (default sensors.source)");
  sub->add_option("--output", args->output, "sensors.csv to write (atomically; - for standard output)")->required();
  sub->add_option("--duration", args->duration_s, "seconds to record")->required()->check(finite_in(0.0, 1e7));
  sub->add_option("--sysfs-root", args->sysfs_root, "sysfs mount point (default iio.sysfs_root, /sys)");
  return [args] { return record(*args); };
}

}  // namespace strapdown::cli
