// strapdown: the tilt-compensated strapdown compass / AHRS node and its tools.
#include <cstdio>
#include <iostream>
#include <map>

#include "platform/linux/cli/commands.hpp"
#include "platform/linux/cli/stop_signals.hpp"

int main(int argc, char** argv) {
  using namespace strapdown::cli;
  CLI::App app{"strapdown: tilt-compensated strapdown magnetic compass and AHRS node"};
  app.require_subcommand(1);
  std::map<CLI::App*, Command> commands;
  auto add = [&](Command (*adder)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    Command command = adder(app);
    commands[app.get_subcommands({})[before]] = command;
  };
  add(add_run);
  add(add_simulate);
  add(add_replay);
  add(add_errbudget);
  add(add_calibrate);
  add(add_calibration);
  add(add_declination);
  add(add_monitor);
  add(add_iio);
  add(add_record);
  add(add_swing);
  // CLI11 would answer an unknown word in the subcommand's place with "A subcommand is required".
  if (argc > 1 && argv[1][0] != '-') {
    std::string known;
    bool found = false;
    for (const CLI::App* sub : app.get_subcommands({})) {
      found = found || sub->get_name() == argv[1];
      known += (known.empty() ? "" : ", ") + sub->get_name();
    }
    if (!found) {
      std::fprintf(stderr, "strapdown: unknown subcommand '%s' (one of: %s; --help for more)\n", argv[1], known.c_str());
      return kExitBadInput;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  for (auto& [sub, command] : commands) {
    if (!sub->parsed()) continue;
    const int code = command();
    // A command stopped by SIGINT/SIGTERM/SIGHUP has cleaned up and said so: now end as the
    // signal would have ended it.
    StopSignals::terminate_if_signalled();
    return code;
  }
  return kExitBadInput;
}
