#!/usr/bin/env bash
# Runs the Google Benchmark suites (Release build) and prints the medians of 5 repetitions:
# the figures in docs/performance.md come from this.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh build
tools/build.sh build
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; load: $(cut -d' ' -f1-3 /proc/loadavg)"
for b in build/bin/*_benchmark; do
  "$b" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true 2>/dev/null | grep -E 'median|Benchmark'
done
