#include "platform/linux/gpio_strap/gpio_strap.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <dirent.h>
#include <gpiod.h>
#include <vector>

namespace strapdown {
namespace {

constexpr const char* kConsumer = "strapdown";

// The chips present, for a message: "gpiochip0, gpiochip1" or "none".
std::string chips_present() {
  std::vector<std::string> names;
  if (DIR* dir = ::opendir("/dev")) {
    while (const dirent* entry = ::readdir(dir)) {
      if (std::strncmp(entry->d_name, "gpiochip", 8) == 0) names.emplace_back(entry->d_name);
    }
    ::closedir(dir);
  }
  std::sort(names.begin(), names.end());
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out.empty() ? "none (no /dev/gpiochipN: a kernel without GPIO_CDEV, or no GPIO driver loaded)" : out;
}

std::string permission_hint(const std::string& chip) {
  return "permission denied opening GPIO chip '" + chip +
         "': the node's user needs read-write access to /dev/gpiochipN (install the udev rule of docs/hardware.md, "
         "which gives it to group 'gpio', and add the user to that group)";
}

bool parse_line_number(const std::string& text, int& out) {
  if (text.empty() || text.size() > 5 || text.find_first_not_of("0123456789") != std::string::npos) return false;
  out = std::atoi(text.c_str());
  return true;
}

}  // namespace

bool parse_strap_text(const std::string& text, GpioStrapSpec& spec, std::string& error) {
  const std::size_t colon = text.rfind(':');
  const std::string usage = "STRAP must be CHIP:LINE or CHIP:SET_LINE/RESET_LINE (e.g. gpiochip0:3 or gpiochip0:3/4), not '" +
                            text + "'";
  if (colon == std::string::npos || colon == 0) {
    error = usage;
    return false;
  }
  GpioStrapSpec out = spec;
  out.chip = text.substr(0, colon);
  const std::string lines = text.substr(colon + 1);
  const std::size_t slash = lines.find('/');
  if (slash == std::string::npos) {
    if (!parse_line_number(lines, out.set_line)) {
      error = usage;
      return false;
    }
    out.reset_line = -1;
  } else if (!parse_line_number(lines.substr(0, slash), out.set_line) ||
             !parse_line_number(lines.substr(slash + 1), out.reset_line) || out.set_line == out.reset_line) {
    error = usage + " (two lines must differ)";
    return false;
  }
  if (out.reset_line < 0 && out.set_level == out.reset_level) {
    error = "one strap line needs different SET and RESET levels (bridge.strap_set_level, bridge.strap_reset_level)";
    return false;
  }
  spec = out;
  return true;
}

GpioStrap::~GpioStrap() { close(); }

void GpioStrap::close() {
  if (set_line_ != nullptr) gpiod_line_release(set_line_);
  if (reset_line_ != nullptr) gpiod_line_release(reset_line_);
  if (chip_ != nullptr) gpiod_chip_close(chip_);
  set_line_ = reset_line_ = nullptr;
  chip_ = nullptr;
}

bool GpioStrap::open(const GpioStrapSpec& spec) {
  close();
  spec_ = spec;
  errno = 0;
  chip_ = gpiod_chip_open_lookup(spec.chip.c_str());
  if (chip_ == nullptr) {
    const int e = errno;
    if (e == EACCES || e == EPERM) {
      error_ = "strap: " + permission_hint(spec.chip);
    } else {
      const std::string lines = spec.reset_line < 0 ? "line " + std::to_string(spec.set_line)
                                                     : "lines " + std::to_string(spec.set_line) + "/" +
                                                           std::to_string(spec.reset_line);
      error_ = "strap: no GPIO chip '" + spec.chip + "' for the strap's " + lines + " (" + std::strerror(e) +
               "; chips present: " + chips_present() + ")";
    }
    return false;
  }
  chip_name_ = gpiod_chip_name(chip_);
  chip_label_ = gpiod_chip_label(chip_);
  const unsigned int lines = gpiod_chip_num_lines(chip_);
  const auto request = [&](int offset, int initial, gpiod_line*& out, const char* role) {
    if (offset < 0 || static_cast<unsigned int>(offset) >= lines) {
      error_ = "strap: GPIO chip " + chip_name_ + " [" + chip_label_ + "] has lines 0-" + std::to_string(lines - 1) +
               ", no " + role + " line " + std::to_string(offset);
      return false;
    }
    gpiod_line* line = gpiod_chip_get_line(chip_, static_cast<unsigned int>(offset));
    if (line == nullptr) {
      error_ = "strap: cannot get " + std::string(role) + " line " + std::to_string(offset) + " of GPIO chip " +
               chip_name_ + ": " + std::strerror(errno);
      return false;
    }
    if (gpiod_line_request_output(line, kConsumer, initial) != 0) {
      const int e = errno;
      std::string why = std::strerror(e);
      if (e == EBUSY) {
        gpiod_line_update(line);
        const char* consumer = gpiod_line_consumer(line);
        why = std::string("busy: already requested by '") + (consumer != nullptr ? consumer : "another process") +
              "' (free it, or pick another line)";
      } else if (e == EACCES || e == EPERM) {
        why = permission_hint(chip_name_);
      }
      error_ = "strap: cannot request " + std::string(role) + " line " + std::to_string(offset) + " of GPIO chip " +
               chip_name_ + " [" + chip_label_ + "] as an output: " + why;
      return false;
    }
    out = line;
    return true;
  };
  if (spec.reset_line < 0) {
    // Resting at the RESET level, so the first SET pulse is an edge.
    if (!request(spec.set_line, spec.reset_level, set_line_, "SET/RESET")) return close(), false;
    level_ = spec.reset_level;
  } else {
    if (!request(spec.set_line, 1 - spec.set_level, set_line_, "SET") ||
        !request(spec.reset_line, 1 - spec.reset_level, reset_line_, "RESET")) {
      return close(), false;
    }
  }
  error_.clear();
  return true;
}

bool GpioStrap::drive(gpiod_line* line, int value) {
  if (gpiod_line_set_value(line, value) != 0) {
    counters_.last_errno = errno;
    ++counters_.write_errors;
    return false;
  }
  return true;
}

// One line: the strap driver turns each edge into a current pulse (the note's capacitor-coupled
// H-bridge), so a pulse is a level change. A SET asked for while the line already rests at the SET
// level (after a fault: the sensor's state is not known) goes through the RESET level first, so
// the SET pulse really fires. Two lines: active, then back at once; the driver's own timing (its
// capacitor) shapes the current, the line is only the trigger.
bool GpioStrap::pulse(StrapPulse pulse) {
  if (set_line_ == nullptr) return false;
  const bool set = pulse == StrapPulse::kSet;
  if (reset_line_ == nullptr) {
    const int target = set ? spec_.set_level : spec_.reset_level;
    if (level_ == target) {
      level_ = -1;  // unknown until the writes below succeed
      if (!drive(set_line_, set ? spec_.reset_level : spec_.set_level)) return false;
      ++(set ? counters_.reset_pulses : counters_.set_pulses);
    }
    level_ = -1;
    if (!drive(set_line_, target)) return false;
    level_ = target;
  } else {
    gpiod_line* line = set ? set_line_ : reset_line_;
    const int active = set ? spec_.set_level : spec_.reset_level;
    if (!drive(line, active)) return false;
    if (!drive(line, 1 - active)) return false;
  }
  ++(set ? counters_.set_pulses : counters_.reset_pulses);
  return true;
}

std::string GpioStrap::describe() const {
  std::string out = "strap: GPIO chip " + chip_name_ + " [" + chip_label_ + "] ";
  if (spec_.reset_line < 0) {
    out += "line " + std::to_string(spec_.set_line) + " (one line, its edges are the pulses: SET = " +
           std::to_string(spec_.set_level) + ", RESET = " + std::to_string(spec_.reset_level) + ")";
  } else {
    out += "SET line " + std::to_string(spec_.set_line) + " (active " + std::to_string(spec_.set_level) +
           "), RESET line " + std::to_string(spec_.reset_line) + " (active " + std::to_string(spec_.reset_level) + ")";
  }
  return out;
}

}  // namespace strapdown
