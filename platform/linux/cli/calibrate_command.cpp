// strapdown calibrate: a recorded swing / tumble / rest (sensors.csv) through the calibrator,
// the fit and its quality printed, and -- when accepted -- committed to the calibration store
// file (the older slot written and fsynced; the other slot keeps the previous calibration).
// strapdown calibration show|check FILE: what the store file holds.
#include <cstdio>
#include <ctime>
#include <memory>
#include <unistd.h>

#include "components/calibration_store/calibration_store.hpp"
#include "libraries/calibrator/calibrator.hpp"
#include "platform/linux/cli/calibrate_can_client.hpp"
#include "platform/linux/cli/commands.hpp"
#include "platform/linux/cli/number_checks.hpp"
#include "platform/linux/cli/stop_signals.hpp"
#include "platform/linux/output_file.hpp"
#include "platform/linux/file_storage.hpp"
#include "platform/linux/sensors_csv.hpp"

namespace strapdown::cli {
namespace {

struct CalibrateArgs {
  std::string input;
  std::string output;
  std::string method = "ellipsoid";
  std::string config;
  double expected_field_G = 0.0;
  double timeout_s = 30.0;
  double max_rms_mG = 0.0;  // 0: relative to the measured noise and the field
  bool quiet = false;
  // Over CAN instead of a file (the two modes are exclusive):
  std::string can;
  std::optional<int> node;
  std::optional<double> duration_s;
  std::optional<double> answer_timeout_s;
  std::vector<const CLI::Option*> file_only;  // options that make no sense with --can
};

CalibrationMethod method_from_name(const std::string& name) {
  return name == "planar" ? CalibrationMethod::kPlanar
         : name == "level" ? CalibrationMethod::kLevel
         : name == "alignment" ? CalibrationMethod::kAlignment
                               : CalibrationMethod::kEllipsoid;
}

// --can IFACE --node N [--method M] [--duration S], or the file mode; a mix is bad input.
int calibrate_dispatch(const CalibrateArgs& a, int (*file_mode)(const CalibrateArgs&)) {
  if (a.can.empty()) {
    if (a.node || a.duration_s || a.answer_timeout_s) {
      std::fprintf(stderr, "strapdown calibrate: --node, --duration and --answer-timeout-s need --can IFACE\n");
      return kExitBadInput;
    }
    if (a.input.empty() || a.output.empty()) {
      std::fprintf(stderr, "strapdown calibrate: give --input FILE --output FILE, or --can IFACE --node N\n");
      return kExitBadInput;
    }
    return file_mode(a);
  }
  for (const CLI::Option* o : a.file_only) {
    if (o->count() > 0) {
      std::fprintf(stderr, "strapdown calibrate: %s is for the file mode, not with --can\n", o->get_name().c_str());
      return kExitBadInput;
    }
  }
  if (!a.node) {
    std::fprintf(stderr, "strapdown calibrate: --can needs --node N (the node to calibrate)\n");
    return kExitBadInput;
  }
  CanCalibrateRequest r;
  r.interface = a.can;
  r.node_id = *a.node;
  r.method = method_from_name(a.method);
  if (a.duration_s) r.duration_s = *a.duration_s;
  if (a.answer_timeout_s) r.answer_timeout_s = *a.answer_timeout_s;
  return calibrate_over_can(r);
}

void print_matrix(const char* name, const Eigen::Matrix3d& m) {
  for (int r = 0; r < 3; ++r) {
    std::printf("  %-22s [%9.6f %9.6f %9.6f]\n", r == 0 ? name : "", m(r, 0), m(r, 1), m(r, 2));
  }
}

void print_record(const CalibrationRecord& rec) {
  const Calibration& t = rec.table;
  char when[64] = "unknown";
  if (rec.made_unix_s > 0) {
    const std::time_t tt = static_cast<std::time_t>(rec.made_unix_s);
    std::tm tm{};
    gmtime_r(&tt, &tm);
    std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tm);
  }
  std::printf("  sensor                 %.*s\n", static_cast<int>(rec.sensor().size()), rec.sensor().data());
  std::printf("  made                   %s\n", when);
  std::printf("  method                 magnetometer %s, accelerometer %s\n", calibration_method_name(rec.method),
              calibration_method_name(rec.acc_method));
  std::printf("  samples                %u\n", rec.sample_count);
  std::printf("  rms residual           %.2f mG\n", rec.rms_residual_mG);
  std::printf("  coverage               %.0f %%\n", rec.coverage_pct);
  std::printf("  field radius           %.1f mG\n", 1000.0 * rec.field_G);
  std::printf("  hard iron              %.1f %.1f %.1f mG\n", 1000.0 * t.hard_iron_G.x(), 1000.0 * t.hard_iron_G.y(),
              1000.0 * t.hard_iron_G.z());
  print_matrix("soft iron", t.soft_iron);
  print_matrix("mag-to-acc alignment", t.mag_to_acc);
  std::printf("  acc offset             %.4f %.4f %.4f g\n", t.acc_offset_g.x(), t.acc_offset_g.y(), t.acc_offset_g.z());
  std::printf("  acc scale              %.4f %.4f %.4f\n", t.acc_scale.x(), t.acc_scale.y(), t.acc_scale.z());
  std::printf("  tilt zero              pitch %.3f deg, roll %.3f deg\n", t.tilt_zero_pitch_deg, t.tilt_zero_roll_deg);
  const DeviationCoefficients& d = t.deviation;
  if (rec.swing_points == 0 && !d.any()) {
    std::printf("  deviation (swing)      none\n");
    return;
  }
  std::printf("  deviation (swing)      A %+.2f B %+.2f C %+.2f D %+.2f E %+.2f deg; %u headings, residual rms %.2f max %.2f deg\n",
              d.a_deg, d.b_deg, d.c_deg, d.d_deg, d.e_deg, rec.swing_points, rec.swing_rms_residual_deg,
              rec.swing_max_residual_deg);
}

void print_quality(const FitQuality& q, CalibrationMethod method) {
  std::printf("quality:\n");
  std::printf("  samples used           %zu\n", q.sample_count);
  if (method == CalibrationMethod::kLevel) {
    std::printf("  mean tilt at rest      pitch %.2f deg, roll %.2f deg\n", q.pitch_span_deg, q.roll_span_deg);
    return;
  }
  std::printf("  rms residual           %.2f mG\n", q.rms_residual_mG);
  if (q.residual_limit_mG > 0.0) {
    std::printf("  measured noise         %.2f mG per axis; residual limit %.2f mG\n", q.noise_mG, q.residual_limit_mG);
  }
  std::printf("  fitted radius          %.1f mG", 1000.0 * q.fitted_radius_G);
  if (q.expected_field_G > 0) {
    std::printf(" (expected %.1f mG, %+.1f %%)", 1000.0 * q.expected_field_G,
                100.0 * (q.fitted_radius_G / q.expected_field_G - 1.0));
  }
  std::printf("\n  soft-iron eigenvalues  %.4f .. %.4f (condition %.3f)\n", q.eigen_min, q.eigen_max, q.condition);
  std::printf("  coverage               %.0f %%%s\n", q.coverage_pct, method == CalibrationMethod::kPlanar ? " of headings" : " of the sphere");
  std::printf("  pitch / roll span      %.0f / %.0f deg\n", q.pitch_span_deg, q.roll_span_deg);
  if (method == CalibrationMethod::kEllipsoid) std::printf("  LM iterations          %d\n", q.iterations);
  if (method == CalibrationMethod::kAlignment) {
    std::printf("  misalignment           %.2f deg; %zu samples left out (accelerated, or outliers of the dip)\n",
                q.misalignment_deg, q.left_out_count);
  }
}

// The calibrator's own progress (coverage, samples held) with the rate and the time left in the
// file; on a terminal only, off with --quiet.
void progress(const Calibrator& c, const SensorsCsvReader& reader, const std::timespec& started) {
  const double done = static_cast<double>(reader.bytes_consumed());
  const double total = static_cast<double>(reader.size_bytes().value_or(0));
  std::timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  const double elapsed_s = static_cast<double>(now.tv_sec - started.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec - started.tv_nsec);
  const double rate = elapsed_s > 0 ? static_cast<double>(reader.rows()) / elapsed_s : 0.0;
  const double fraction = total > 0 ? done / total : 0.0;
  const long left_s = fraction > 0 ? static_cast<long>(elapsed_s * (1 - fraction) / fraction + 0.5) : 0;
  const int width = 30;
  const int filled = static_cast<int>(width * std::min(1.0, c.coverage_pct() / 100.0));
  std::fprintf(stderr, "\r[%.*s%*s] coverage %3.0f %%, %zu samples held, %3.0f %% of the file, %.0f rows/s, ETA %ld:%02ld:%02ld ",
               filled, "##############################", width - filled, "", c.coverage_pct(), c.sample_count(),
               100.0 * fraction, rate, left_s / 3600, left_s / 60 % 60, left_s % 60);
  std::fflush(stderr);
}

int calibrate(const CalibrateArgs& a) {
  const StopSignals stop;
  std::optional<NodeConfig> config = load_config_or_report(a.config);
  if (!config) return kExitBadInput;
  CalibratorOptions options;
  options.method = method_from_name(a.method);
  options.expected_field_G = a.expected_field_G;
  options.timeout_s = a.timeout_s;
  options.max_rms_residual_mG = a.max_rms_mG;
  options.two_axis_tilt = config->attitude.tilt_sensor == TiltSensorKind::kTwoAxis;
  if (same_regular_file(a.input, a.output)) {
    std::fprintf(stderr, "strapdown calibrate: --output '%s' is the input file: refused (it would be destroyed)\n",
                 a.output.c_str());
    return kExitBadInput;
  }
  SensorsCsvReader reader(config->attitude.tilt_sensor);
  // What acquisition flagged when the file was recorded (a `flags` column): a conversion clipped at
  // an ADC rail looks like any other field in the file, only the flag tells.
  reader.read_recorded_flags(true);
  if (!reader.open(a.input)) {
    std::fprintf(stderr, "strapdown calibrate: %s\n", reader.error().c_str());
    return kExitBadInput;
  }
  FileStorage storage(a.output);
  CalibrationStore store(storage, config->calibration.sensor_id);
  store.load();  // the new fit replaces only its own part of the current calibration
  CalibrationRecord base = store.active_record();
  if (!store.has_active_slot()) base = CalibrationRecord{};
  auto calibrator = std::make_unique<Calibrator>(options);  // ~60 kB: not on the stack
  // The alignment fit needs the field corrected for hard and soft iron first. Without that part in
  // the store, the same tumble serves both: the ellipsoid is fitted from it first (one read of the
  // file, two collections), then the alignment on top of it, and both are committed together.
  std::unique_ptr<Calibrator> iron;
  if (options.method == CalibrationMethod::kAlignment && !calibration_fit::has_iron_calibration(base)) {
    CalibratorOptions ellipsoid = options;
    ellipsoid.method = CalibrationMethod::kEllipsoid;
    iron = std::make_unique<Calibrator>(ellipsoid);
  }
  const bool tty = !a.quiet && ::isatty(::fileno(stderr)) != 0;
  std::timespec started{};
  clock_gettime(CLOCK_MONOTONIC, &started);
  std::size_t done = 0;
  SensorSample s;
  SensorsCsvReader::Status status;
  while (StopSignals::received() == 0 && (status = reader.next(s)) == SensorsCsvReader::Status::kSample) {
    ++done;
    const CollectionState state = calibrator->add(s);
    const CollectionState iron_state = iron ? iron->add(s) : CollectionState::kFull;
    if (tty && done % 200 == 0) progress(*calibrator, reader, started);
    if (state != CollectionState::kCollecting && iron_state != CollectionState::kCollecting) break;
  }
  if (StopSignals::received() != 0) {
    if (tty) std::fputc('\n', stderr);
    std::fprintf(stderr, "strapdown calibrate: stopped by %s after %zu rows; nothing fitted, %s unchanged\n",
                 StopSignals::name(StopSignals::received()), done, a.output.c_str());
    return kExitBadInput;
  }
  if (status == SensorsCsvReader::Status::kError) {
    if (tty) std::fputc('\n', stderr);
    std::fprintf(stderr, "strapdown calibrate: %s: %s\n", a.input.c_str(), reader.error().c_str());
    return kExitBadInput;
  }
  if (tty) {
    progress(*calibrator, reader, started);
    std::fputc('\n', stderr);
  }
  std::printf("collected %zu samples from %zu rows; coverage %.0f %%; %s\n", calibrator->sample_count(), done,
              calibrator->coverage_pct(),
              calibrator->state() == CollectionState::kCollecting ? "end of file" : calibrator->stop_reason().c_str());
  if (calibrator->saturated_count() > 0) {
    std::printf("left out %zu samples flagged saturated (a count at an ADC rail: the field is clipped)\n",
                calibrator->saturated_count());
  }
  if (calibrator->faulty_count() > 0) std::printf("skipped %zu samples flagged faulty\n", calibrator->faulty_count());
  if (!reader.has_recorded_flags()) std::printf("no flags column: samples saturated at an ADC rail cannot be told apart\n");

  if (iron) {
    const FitResult iron_result = iron->fit(base);
    std::printf("no hard/soft-iron calibration in %s: fitted first from the same tumble\nmethod %s\n", a.output.c_str(),
                calibration_method_name(CalibrationMethod::kEllipsoid));
    print_quality(iron_result.quality, CalibrationMethod::kEllipsoid);
    if (!iron_result.accepted) {
      std::printf("REJECTED: %s\n", iron_result.reason.c_str());
      std::fprintf(stderr, "strapdown calibrate: rejected: the hard/soft-iron fit the alignment needs: %s\n",
                   iron_result.reason.c_str());
      return kExitRejected;
    }
    base = iron_result.record;
  }
  const FitResult result = calibrator->fit(base);
  std::printf("method %s\n", calibration_method_name(options.method));
  print_quality(result.quality, options.method);
  if (!result.accepted) {
    std::printf("REJECTED: %s\n", result.reason.c_str());
    std::fprintf(stderr, "strapdown calibrate: rejected: %s\n", result.reason.c_str());
    return kExitRejected;
  }
  CalibrationRecord record = result.record;
  record.made_unix_s = static_cast<std::int64_t>(std::time(nullptr));
  const CommitResult committed = store.commit(record);
  if (committed != CommitResult::kOk) {
    std::fprintf(stderr, "strapdown calibrate: %s: %s (%s)\n", a.output.c_str(), commit_result_text(committed),
                 storage.last_error().c_str());
    return kExitBadInput;
  }
  store.run(FrameContext{});  // no loop here: take the staged table at once
  std::printf("ACCEPTED: written to %s slot %c, sequence %u\n", a.output.c_str(), slot_letter(store.active_slot()),
              store.active_sequence());
  print_record(store.active_record());
  return kExitOk;
}

struct ShowArgs {
  std::string file;
  std::string config;
};

int show_or_check(const ShowArgs& a, bool check) {
  std::optional<NodeConfig> config = load_config_or_report(a.config);
  if (!config) return kExitBadInput;
  FileStorage storage(a.file);
  CalibrationStore store(storage, config->calibration.sensor_id);
  const bool valid = store.load();
  if (check) {
    std::printf("%s: %s\n", a.file.c_str(), valid ? "a valid calibration slot exists" : "no valid calibration slot");
    return valid ? kExitOk : kExitRejected;
  }
  if (store.slot(StorageSlot::kA).status == SlotStatus::kMissing && store.slot(StorageSlot::kB).status == SlotStatus::kMissing &&
      storage.last_error().size() > 0 && !valid) {
    std::fprintf(stderr, "strapdown calibration show: %s: %s\n", a.file.c_str(), storage.last_error().c_str());
    return kExitBadInput;
  }
  std::printf("%s (this node's sensor: %s)\n", a.file.c_str(), config->calibration.sensor_id.c_str());
  for (StorageSlot s : {StorageSlot::kA, StorageSlot::kB}) {
    const SlotInfo& info = store.slot(s);
    if (info.status == SlotStatus::kValid || info.status == SlotStatus::kWrongSensor) {
      std::printf("slot %c: %s, sequence %u", slot_letter(s), slot_status_text(info.status), info.sequence);
      if (info.status == SlotStatus::kWrongSensor) {
        std::printf(" '%.*s' -- rejected", static_cast<int>(info.record.sensor().size()), info.record.sensor().data());
      }
      std::printf("\n");
      print_record(info.record);
    } else {
      std::printf("slot %c: invalid: %s\n", slot_letter(s), slot_status_text(info.status));
    }
  }
  if (valid) {
    std::printf("active: slot %c, sequence %u\n", slot_letter(store.active_slot()), store.active_sequence());
  } else {
    std::printf("active: none -- identity calibration, the node reports 'uncalibrated'\n");
  }
  return kExitOk;
}

}  // namespace

Command add_calibrate(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* sub = app.add_subcommand("calibrate", "fit a hard/soft-iron or leveling calibration from sensors.csv and "
                                                  "commit it to the calibration store file; or calibrate a running "
                                                  "node over CAN (--can IFACE --node N)");
  args->file_only.push_back(sub->add_option("--input", args->input, "sensors.csv recorded during a swing, tumble or rest"));
  args->file_only.push_back(
      sub->add_option("--output", args->output, "calibration store file (created, or its older slot replaced)"));
  sub->add_option("--method", args->method,
                  "ellipsoid (tumble) | planar (level swing) | level (rest on a level surface) | alignment "
                  "(tumble, after ellipsoid: magnetometer-to-accelerometer rotation)")
      ->check(CLI::IsMember({"ellipsoid", "planar", "level", "alignment"}));
  args->file_only.push_back(
      sub->add_option("--config", args->config, "configuration file (TOML): sensor identity, tilt sensor"));
  args->file_only.push_back(sub->add_option("--expected-field-G", args->expected_field_G,
                                            "Earth field strength here, gauss (ellipsoid radius held to it); 0 = unknown")
                                ->check(finite_in(0.0, 2.0)));
  args->file_only.push_back(
      sub->add_option("--timeout-s", args->timeout_s, "no new orientation for this long ends the collection")
          ->check(finite_in(0.1, 1e6)));
  args->file_only.push_back(
      sub->add_option("--max-rms-mG", args->max_rms_mG, "reject a fit whose rms residual exceeds this (default: 3 x the measured noise + 1 % of the field)")
          ->check(finite_in(0.01, 1000.0)));
  args->file_only.push_back(sub->add_flag("--quiet", args->quiet, "no progress bar on a terminal"));
  sub->add_option("--can", args->can, "calibrate the node on this SocketCAN interface (e.g. can0, vcan0)");
  sub->add_option("--node", args->node, "with --can: the node ID to calibrate")->check(CLI::Range(1, 255));
  sub->add_option("--duration", args->duration_s, "with --can: seconds to collect before the fit (default 60)")
      ->check(finite_in(0.5, 3600.0));
  sub->add_option("--answer-timeout-s", args->answer_timeout_s,
                  "with --can: how long to wait for each answer of the node (default 1)")
      ->check(finite_in(0.01, 60.0));
  return [args] { return calibrate_dispatch(*args, calibrate); };
}

Command add_calibration(CLI::App& app) {
  auto show = std::make_shared<ShowArgs>();
  auto check = std::make_shared<ShowArgs>();
  CLI::App* sub = app.add_subcommand("calibration", "inspect a calibration store file");
  sub->require_subcommand(1);
  CLI::App* s = sub->add_subcommand("show", "print both slots (valid or why not) and the active one");
  s->add_option("file", show->file, "calibration store file")->required();
  s->add_option("--config", show->config, "configuration file (TOML): this node's sensor identity");
  CLI::App* c = sub->add_subcommand("check", "exit 0 when a valid slot exists, 1 when none does");
  c->add_option("file", check->file, "calibration store file")->required();
  c->add_option("--config", check->config, "configuration file (TOML): this node's sensor identity");
  return [show, check, s] { return s->parsed() ? show_or_check(*show, false) : show_or_check(*check, true); };
}

}  // namespace strapdown::cli
