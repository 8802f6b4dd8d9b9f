// The command line: one file per subcommand. Exit codes: 0 success, 1 a result the user must act
// on (e.g. a rejected calibration), 2 bad input (arguments, config, files), 3 `run` ran to its
// end but an output lost data (CAN log lines not written): distinct from 2 so a script or a
// service manager can tell "the node was never started" from "its record is incomplete".
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "components/ahrs/ahrs.hpp"
#include "libraries/geomagnetic_model/geomagnetic_model.hpp"
#include "libraries/node_config/node_config.hpp"

namespace strapdown::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitRejected = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitOutputLost = 3;

// `replay` times its tasks against their budgets on every 16th frame (6 times a second of a
// 100 Hz recording; replay_command.cpp says why), and the benchmark of its pipeline likewise.
inline constexpr int kReplayBudgetTimingEvery = 16;

// Each add_* registers a subcommand and returns a function that runs it after parsing.
using Command = std::function<int()>;
Command add_simulate(CLI::App& app);
Command add_replay(CLI::App& app);
Command add_run(CLI::App& app);
Command add_errbudget(CLI::App& app);
Command add_calibrate(CLI::App& app);
Command add_calibration(CLI::App& app);
Command add_declination(CLI::App& app);
Command add_monitor(CLI::App& app);
Command add_iio(CLI::App& app);
Command add_record(CLI::App& app);
Command add_swing(CLI::App& app);

// Loads --config (or the defaults); on error prints every problem and returns nullopt.
std::optional<NodeConfig> load_config_or_report(const std::string& path);
// One line of what the AHRS did (alignments, gravity refused, the gyro/field checks): how an
// installer sees that a filter aligned once and stayed there, or kept starting over. Empty when
// the AHRS never ran (no gyro).
std::string ahrs_summary(const Ahrs::Counters& c);

// Start-up of the geomagnetic part: a zero position.decimal_year becomes today's date, and the
// configured model is loaded (once). On error prints it, prefixed by `command`, and returns null.
void resolve_position_date(NodeConfig& config);
std::unique_ptr<GeomagneticModel> load_model_or_report(const NodeConfig& config, const char* command);
// The simulator's Earth field (strength, dip, declination) from the model at the configured
// position and date: a simulated flight happens where the node believes it is.
void simulate_field_at_position(const GeomagneticModel& model, NodeConfig& config);

}  // namespace strapdown::cli
