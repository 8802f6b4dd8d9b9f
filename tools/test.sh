#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh test
tools/build.sh build
(cd build && ctest --output-on-failure -j"$(nproc)")

# Sanitizers (issue 6): the unit tests again under AddressSanitizer + UndefinedBehaviorSanitizer;
# any report is fatal. Not here: the real bus (vcan), benchmarks, fuzzing, soak runs.
SECONDS=0
tools/build.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTRAPDOWN_SANITIZE=ON
lsan_suppressions=$PWD/tools/lsan-suppressions.txt  # third-party caches only (fontconfig)
(cd build-asan &&
  ASAN_OPTIONS=halt_on_error=1:abort_on_error=1:detect_leaks=1 \
  LSAN_OPTIONS=suppressions=$lsan_suppressions:print_suppressions=0 \
  UBSAN_OPTIONS=halt_on_error=1:abort_on_error=1:print_stacktrace=1 \
  ctest --output-on-failure -j2 -LE "vcan|benchmark|fuzz|soak|install")
echo "test: sanitizer pass took ${SECONDS} s"

# Fuzzing (issue 6): every libFuzzer target for a short run on a copy of its seed corpus.
SECONDS=0
tools/fuzz.sh 15
echo "test: fuzz pass took ${SECONDS} s"
