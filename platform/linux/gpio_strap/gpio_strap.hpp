// The set/reset strap driver on a GPIO line (or a SET line and a RESET line), through libgpiod's
// character-device API (/dev/gpiochipN; Debian 12: libgpiod 1.6, the v1 C API). Design note:
// README.md here; wiring and permissions: docs/hardware.md.
//
// open() allocates (libgpiod's chip and line objects, the messages); pulse() is one or two
// GPIOHANDLE_SET_LINE_VALUES ioctls on the requested line and allocates nothing.
#pragma once

#include <cstdint>
#include <string>

#include "interfaces/strap_port.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace strapdown {

struct GpioStrapSpec {
  std::string chip = "gpiochip0";  // gpiod_chip_open_lookup: "gpiochip0", "0", a label or "/dev/gpiochip0"
  int set_line = 0;
  int reset_line = -1;             // -1: one line, its edges are the pulses
  int set_level = 1;               // one line: the level of a SET pulse; two lines: SET's active level
  int reset_level = 0;             // one line: the level of a RESET pulse; two lines: RESET's active level
};

// "CHIP:LINE" or "CHIP:SET_LINE/RESET_LINE" (the STRAP of --sensors bridge:ADC,STRAP) over
// `spec`, which keeps its levels. False with `error` naming what is wrong.
bool parse_strap_text(const std::string& text, GpioStrapSpec& spec, std::string& error);

class GpioStrap final : public StrapPort {
 public:
  struct Counters {
    std::uint32_t set_pulses = 0;     // pulses fired (a SET on a line already SET counts its RESET too)
    std::uint32_t reset_pulses = 0;
    std::uint32_t write_errors = 0;   // line writes the kernel refused (each a strap fault)
    int last_errno = 0;
  };

  GpioStrap() = default;
  ~GpioStrap() override;
  GpioStrap(const GpioStrap&) = delete;
  GpioStrap& operator=(const GpioStrap&) = delete;

  // Opens the chip and requests the line(s) as outputs, consumer "strapdown", at the level that
  // makes the first SET an edge. False with error(): which chip and line, why (missing, busy and
  // by whom, permission), and the chips present.
  bool open(const GpioStrapSpec& spec);
  bool pulse(StrapPulse pulse) override;

  const std::string& error() const { return error_; }
  const Counters& counters() const { return counters_; }
  // "gpiochip0 [gpio-loop] line 3 (one line: SET = 1, RESET = 0)": the start-up message.
  std::string describe() const;

 private:
  bool drive(gpiod_line* line, int value);
  void close();

  GpioStrapSpec spec_;
  gpiod_chip* chip_ = nullptr;
  gpiod_line* set_line_ = nullptr;
  gpiod_line* reset_line_ = nullptr;  // null with one line
  int level_ = -1;                    // the one line's last level written
  std::string chip_name_, chip_label_;
  std::string error_;
  Counters counters_{};
};

}  // namespace strapdown
