// Fuzz-target support: an invariant that does not hold is a finding, reported like a crash so
// libFuzzer saves the input (crash-*) and the run fails.
#pragma once

#include <cstdio>

#define FUZZ_CHECK(cond, ...)                                                   \
  do {                                                                          \
    if (!(cond)) {                                                              \
      std::fprintf(stderr, "invariant broken at %s:%d: %s: ", __FILE__, __LINE__, #cond); \
      std::fprintf(stderr, __VA_ARGS__);                                        \
      std::fputc('\n', stderr);                                                 \
      __builtin_trap();                                                         \
    }                                                                           \
  } while (0)
