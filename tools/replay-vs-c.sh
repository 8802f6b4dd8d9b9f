#!/usr/bin/env bash
# strapdown replay beside its floor: builds tools/replay_floor (a minimal C program doing the same
# read-compute-write with strtod, the README's equations and printf), simulates a recording, then
# runs both on it in turn (interleaved, RUNS times each) and prints the CPU time (user + system)
# and the peak resident memory of each (wait4 in tools/replay_floor/measure.c), their medians and the ratio.
#   tools/replay-vs-c.sh [ROWS] [RUNS]      (defaults: 360000 rows = 1 h at 100 Hz, 5 runs)
set -euo pipefail
cd "$(dirname "$0")/.."
rows=${1:-360000}
runs=${2:-5}
tools/build.sh build
work=$(mktemp -d /tmp/replay-vs-c.XXXXXX)
trap 'rm -rf "$work"' EXIT
cc -O2 -o "$work/replay_floor" tools/replay_floor/replay_floor.c -lm
cc -O2 -o "$work/measure" tools/replay_floor/measure.c
build/bin/strapdown simulate --profile cruise --rate 100 --duration "$(python3 -c "print($rows / 100)")" \
  --output "$work/sensors.csv"
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; load: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "input: $rows rows, $(stat -c %s "$work/sensors.csv") bytes"
python3 - "$work" "$runs" <<'PY'
import os, statistics, subprocess, sys
work, runs = sys.argv[1], int(sys.argv[2])
sensors = f"{work}/sensors.csv"
commands = {
    "strapdown replay": ["build/bin/strapdown", "replay", "--input", sensors, "--output", f"{work}/solution.csv"],
    "C floor (strtod, equations, printf)": [f"{work}/replay_floor"],
}
def measure(argv):
    floor = "replay_floor" in argv[0]
    stdin = open(sensors, "rb") if floor else subprocess.DEVNULL
    stdout = open(f"{work}/floor.csv", "wb") if floor else subprocess.DEVNULL
    p = subprocess.run([f"{work}/measure"] + argv, stdin=stdin, stdout=stdout, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"{argv[0]} failed ({p.returncode}): {p.stderr}")
    fields = dict(f.split("=") for f in p.stderr.strip().splitlines()[-1].split()[1:])
    return float(fields["cpu_s"]), int(fields["peak_rss_kB"])
cpu = {name: [] for name in commands}
rss = {name: [] for name in commands}
for _ in range(runs):
    for name, argv in commands.items():
        c, m = measure(argv)
        cpu[name].append(c)
        rss[name].append(m)
for name in commands:
    print(f"{name:40s} CPU median {statistics.median(cpu[name]):.3f} s  (runs: "
          + " ".join(f"{c:.3f}" for c in cpu[name]) + f")  peak RSS {max(rss[name]) / 1024:.1f} MiB")
names = list(commands)
ratio = statistics.median(cpu[names[0]]) / statistics.median(cpu[names[1]])
print(f"ratio strapdown / floor: {ratio:.2f} ({'faster' if ratio < 1 else 'slower'} than the C program)")
PY
