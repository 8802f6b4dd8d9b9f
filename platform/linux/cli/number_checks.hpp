// One check for every numeric command-line option: the value is a finite number within its range.
// CLI11's Range lets NaN through (every comparison with NaN is false), and NaN or infinity in a
// duration, a rate or an angle ran `simulate` forever or wrote nonsense; so every floating-point
// option of every command uses this instead, and a bad value is exit code 2 with a message naming
// the option and its range.
#pragma once

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <string>

namespace strapdown::cli {

enum class Ends { kClosed, kOpenBelow, kOpenAbove, kOpen };

namespace detail {
inline std::string bound_text(double v) {
  char buffer[32];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}
}  // namespace detail

// A finite number in [min, max], or with an open end: (min, max], [min, max), (min, max).
inline CLI::Validator finite_in(double min, double max, Ends ends = Ends::kClosed) {
  const bool open_below = ends == Ends::kOpenBelow || ends == Ends::kOpen;
  const bool open_above = ends == Ends::kOpenAbove || ends == Ends::kOpen;
  const std::string range = std::string(open_below ? "(" : "[") + detail::bound_text(min) + ", " +
                            detail::bound_text(max) + (open_above ? ")" : "]");
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double v = 0.0;
        const char* first = text.data();
        const char* last = text.data() + text.size();
        if (first != last && *first == '+') ++first;
        const auto [end, ec] = std::from_chars(first, last, v);
        if (first == last || end != last || (ec != std::errc() && ec != std::errc::result_out_of_range)) {
          return "'" + text + "' is not a number";
        }
        if (ec == std::errc::result_out_of_range || !std::isfinite(v)) return "'" + text + "' is not a finite number";
        if (v < min || v > max || (open_below && v == min) || (open_above && v == max)) {
          return text + " is outside " + range;
        }
        return std::string();
      },
      "FINITE in " + range);
}

// A finite number greater than zero, up to max.
inline CLI::Validator positive_up_to(double max) { return finite_in(0.0, max, Ends::kOpenBelow); }

}  // namespace strapdown::cli
