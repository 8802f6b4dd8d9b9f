#!/usr/bin/env bash
# CPU (getrusage), resident memory and sample-to-write() latency of the node's main job, at the
# default rates and at 10x the frame rate, over SECONDS (default 60) each. Figures for
# docs/performance.md; runs in real time, so it is not part of tools/test.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
tools/install-deps.sh build
tools/build.sh build
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# A 1 ms frame cannot hold the default budgets (5470 us together; the config refuses it): these
# add up to 945 us.
printf '[frame]\nrate_Hz = 1000.0\n[budget]\nset_reset_sequencer_us = 300\nsensor_acquisition_us = 50\nattitude_heading_us = 50\naccel_monitor_us = 25\nahrs_us = 25\noutput_us = 150\ngeomagnetic_monitor_us = 100\ncalibration_store_us = 20\nstatus_us = 25\ncan_node_services_us = 100\ncan_calibration_us = 50\nservice_heartbeat_us = 50\n' > "$work/rate10x.toml"
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; load: $(cut -d' ' -f1-3 /proc/loadavg)"
for run in "default 100 Hz:" "10x, 1000 Hz:--config $work/rate10x.toml"; do
  label=${run%%:*}
  args=${run#*:}
  echo "== $label ($seconds s, simulated flight, CANaerospace frames to a candump log)"
  # shellcheck disable=SC2086
  build/bin/strapdown run --duration "$seconds" --can-log "$work/can.log" --calibration "$work/none.bin" $args 2>/dev/null |
    grep -E 'frames,|latency|resources|set_reset|attitude_heading|output_publisher'
done
