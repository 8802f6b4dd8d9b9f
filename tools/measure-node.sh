#!/usr/bin/env bash
# CPU (getrusage), resident memory and sample-to-write() latency of the node's main job, over
# SECONDS (default 60) each: at the default rates with set/reset every frame, the same with
# set/reset every 10th frame, at 10x the frame rate, and next to them the floor
# (tools/node_floor/node_floor.c: sleep to each frame + the README's equations + as many candump
# writes per second as the node sent, nothing else), run in between. Figures for
# docs/performance.md; runs in real time, so it is not part of tools/test.sh.
#   tools/measure-node.sh [SECONDS]            the runs above, on the machine as it is
#   tools/measure-node.sh SECONDS --under-load one busy loop per core, the node at the default
#                                              scheduler and then SCHED_FIFO 50 + mlockall
#                                              ([realtime], needs root or CAP_SYS_NICE/IPC_LOCK)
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
if [ "${2:-}" = "--under-load" ]; then
  printf '[realtime]\nfifo_priority = 50\nlock_memory = true\nprefault_stack_kB = 256\n' > "$work/fifo.toml"
  burners=()
  for _ in $(seq "$(nproc)"); do sh -c 'while :; do :; done' & burners+=($!); done
  trap 'kill "${burners[@]}" 2>/dev/null; rm -rf "$work"' EXIT
  for run in "default scheduler, $(nproc) busy loops:" "SCHED_FIFO 50 + mlockall, $(nproc) busy loops:--config $work/fifo.toml"; do
    label=${run%%:*}
    args=${run#*:}
    echo "== $label ($seconds s, 100 Hz, CANaerospace frames to a candump log)"
    # shellcheck disable=SC2086
    build/bin/strapdown run --duration "$seconds" --can-log "$work/can.log" --calibration "$work/none.bin" $args 2>&1 |
      grep -E 'frames,|outages|real time|latency|resources|set_reset'
  done
  exit 0
fi
cc -O2 -o "$work/node_floor" tools/node_floor/node_floor.c -lm
printf '[set_reset]\ncycle_every_frames = 10\n' > "$work/every10.toml"
filter='frames,|latency|resources|set_reset|attitude_heading|output_publisher|frames sent'
node() {
  # shellcheck disable=SC2086
  build/bin/strapdown run --duration "$seconds" --can-log "$work/can.log" --calibration "$work/none.bin" "$@" 2>/dev/null |
    grep -E "$filter" | tee "$work/last.txt"
}
echo "== default 100 Hz, set/reset every frame ($seconds s, simulated flight, CANaerospace frames to a candump log)"
node
# The floor writes as many lines per second as the node just did.
sent=$(sed -n 's/.* \([0-9]*\) frames sent.*/\1/p' "$work/last.txt")
echo "== floor: sleep + equations + the same writes ($((sent / seconds)) lines/s), 100 Hz"
"$work/node_floor" "$seconds" 100 "$((sent / seconds))" "$work/floor.log"
echo "== default 100 Hz, set/reset every 10th frame"
node --config "$work/every10.toml"
echo "== 10x, 1000 Hz, set/reset every frame"
node --config "$work/rate10x.toml"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
