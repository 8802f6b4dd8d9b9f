// SIGINT, SIGTERM and SIGHUP end the long commands (replay, simulate, calibrate) cleanly: the
// handler only records the signal and interrupts a blocked read or write (no SA_RESTART); the
// command's loop sees it, stops, abandons its outputs (OutputFile leaves nothing behind), prints
// a summary, and the process then dies of that same signal (terminate_if_signalled), so a shell,
// a pipeline or a service manager sees how it ended.
#pragma once

#include <csignal>

namespace strapdown::cli {

class StopSignals {
 public:
  StopSignals();  // installs the handlers
  // 0 while no terminating signal has arrived, else its number.
  static int received();
  static const char* name(int signal);
  // After the command's clean-up: if a signal stopped it, take the signal's default action.
  static void terminate_if_signalled();
};

}  // namespace strapdown::cli
