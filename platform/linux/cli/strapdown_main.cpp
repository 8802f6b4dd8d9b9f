// strapdown: the tilt-compensated strapdown compass / AHRS node and its tools.
#include <cstdio>
#include <iostream>
#include <map>

#include "platform/linux/cli/commands.hpp"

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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  for (auto& [sub, command] : commands) {
    if (sub->parsed()) return command();
  }
  return kExitBadInput;
}
