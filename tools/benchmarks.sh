#!/usr/bin/env bash
# Runs the Google Benchmark suites (Release build) and prints the medians of 5 repetitions:
# the figures in docs/performance.md come from this. Then issue 13 item 3's ratio: the pipeline
# as `strapdown replay` runs it against the bare equations (target <= 3x, and <= 200 ns).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh build
tools/build.sh build
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; load: $(cut -d' ' -f1-3 /proc/loadavg)"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for b in build/bin/*_benchmark; do
  "$b" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true 2>/dev/null | grep -E 'median|Benchmark' |
    tee "$work/$(basename "$b").txt"
done
# CPU time (the third column: Google Benchmark's "CPU", less sensitive to the other cores' load).
awk '/BM_ReplayPipelinePerSample\/0\/0_median/ { replay = $4 } /BM_BareEquationsPerSample_median/ { bare = $4 }
     END { if (replay && bare) printf "replay pipeline %.0f ns / bare equations %.1f ns per sample: %.2fx (target <= 3x, <= 200 ns)\n", replay, bare, replay / bare }' \
  "$work/pipeline_benchmark.txt"
