// One CSV line built in a fixed buffer with std::to_chars, then written with one fwrite.
// to_chars with a precision prints the digits printf("%.Nf") prints (both exact, C locale, no
// allocation, no locale lock) at a fraction of its cost; without one, the shortest decimal that
// reads back as the same double.
#pragma once

#include <charconv>
#include <string_view>
#include <cstdint>
#include <cstdio>

#include "interfaces/clock_port.hpp"

namespace strapdown {

class TextLine {
 public:
  // Room for 16 fixed-point fields of any double (1e308 with 12 decimals is 323 characters).
  static constexpr std::size_t kCapacity = 16 * 340;

  void fixed(double value, int decimals) { put(std::to_chars(p_, end(), value, std::chars_format::fixed, decimals)); }
  void shortest(double value) { put(std::to_chars(p_, end(), value)); }
  void integer(std::int64_t value) { put(std::to_chars(p_, end(), value)); }
  void boolean(bool value) { character(value ? '1' : '0'); }
  void character(char c) {
    if (p_ < end()) *p_++ = c;
  }
  void text(std::string_view t) {
    for (char c : t) character(c);
  }
  // Seconds with 9 decimals from integer nanoseconds, exactly ("%.9f" of the double agrees up to
  // about 52 days; beyond that the double has lost nanoseconds that the integer still has).
  void seconds_ns(TimeNs t_ns) {
    std::uint64_t magnitude = t_ns < 0 ? 0 - static_cast<std::uint64_t>(t_ns) : static_cast<std::uint64_t>(t_ns);
    if (t_ns < 0) character('-');
    put(std::to_chars(p_, end(), magnitude / 1'000'000'000u));
    character('.');
    std::uint64_t fraction = magnitude % 1'000'000'000u;
    if (end() - p_ < 9) return;
    for (int i = 8; i >= 0; --i) {
      p_[i] = static_cast<char>('0' + fraction % 10);
      fraction /= 10;
    }
    p_ += 9;
  }
  // Writes the line and starts the next one.
  void write_line(std::FILE* out) {
    character('\n');
    fwrite_unlocked(buffer_, 1, static_cast<std::size_t>(p_ - buffer_), out);
    p_ = buffer_;
  }

 private:
  char* end() { return buffer_ + kCapacity; }
  void put(std::to_chars_result r) {
    if (r.ec == std::errc()) p_ = r.ptr;  // cannot fail within kCapacity; a failure writes nothing
  }

  char buffer_[kCapacity];
  char* p_ = buffer_;
};

}  // namespace strapdown
