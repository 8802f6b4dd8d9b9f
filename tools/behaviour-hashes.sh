#!/usr/bin/env bash
# Prints sha256 of what must not change under a structural refactor (issue 9): `replay`'s
# solution.csv for several simulated flights (with and without a position), and the frames of
# `run --can-log` for both CAN profiles with time stamps stripped.
# Usage: tools/behaviour-hashes.sh [BUILD_DIR]   (default build/; run it on two builds and diff)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "${1:-build}")/bin/strapdown
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

hash() { sha256sum "$1" | cut -d' ' -f1; }

# Simulated flights (fixed seed from the config, fixed date), replayed with and without a position.
for profile in static turn cruise tilt-sweep tumble; do
  "$bin" simulate --profile "$profile" --duration 30 --output "$work/$profile.csv" >/dev/null
  printf '%-40s %s\n' "simulate $profile sensors.csv" "$(hash "$work/$profile.csv")"
  "$bin" replay --input "$work/$profile.csv" --output "$work/$profile-solution.csv" >/dev/null
  printf '%-40s %s\n' "replay $profile" "$(hash "$work/$profile-solution.csv")"
  "$bin" replay --input "$work/$profile.csv" --output "$work/$profile-pos-solution.csv" \
    --lat 47.4 --lon 8.5 --year 2027.0 >/dev/null
  printf '%-40s %s\n' "replay $profile --lat 47.4 --lon 8.5" "$(hash "$work/$profile-pos-solution.csv")"
  "$bin" replay --input "$work/$profile.csv" --output "$work/$profile-south-solution.csv" \
    --lat -45.0 --lon 170.0 --year 2026.5 >/dev/null
  printf '%-40s %s\n' "replay $profile --lat -45 --lon 170" "$(hash "$work/$profile-south-solution.csv")"
done

# The frames a node sends (run --can-log), time stamps stripped. `run` is real time: under load a
# frame can start late and be skipped, which changes what is sent. A virtual CLOCK_MONOTONIC
# (LD_PRELOAD: clock_gettime returns the virtual time and moves it on by 1 ns, so any wait that
# polls the clock ends; clock_nanosleep -- the frames and the strap's settle wake-ups -- moves it
# to the wake-up time) makes the schedule exact, so the
# frames of the same flight are the same every run.
cat >"$work/virtual_clock.c" <<'C'
#define _GNU_SOURCE
#include <dlfcn.h>
#include <time.h>
static long long virtual_ns = 1000000000LL;
static void to_ts(long long ns, struct timespec* ts) { ts->tv_sec = ns / 1000000000LL; ts->tv_nsec = ns % 1000000000LL; }
int clock_gettime(clockid_t id, struct timespec* ts) {
  if (id == CLOCK_MONOTONIC) { to_ts(virtual_ns++, ts); return 0; }
  int (*real)(clockid_t, struct timespec*) = (int (*)(clockid_t, struct timespec*))dlsym(RTLD_NEXT, "clock_gettime");
  return real(id, ts);
}
int clock_nanosleep(clockid_t id, int flags, const struct timespec* t, struct timespec* rem) {
  if (id == CLOCK_MONOTONIC) {
    const long long ns = t->tv_sec * 1000000000LL + t->tv_nsec;
    if (flags & TIMER_ABSTIME) { if (ns > virtual_ns) virtual_ns = ns; } else { virtual_ns += ns; }
    return 0;
  }
  int (*real)(clockid_t, int, const struct timespec*, struct timespec*) =
      (int (*)(clockid_t, int, const struct timespec*, struct timespec*))dlsym(RTLD_NEXT, "clock_nanosleep");
  return real(id, flags, t, rem);
}
C
cc -O2 -shared -fPIC -o "$work/virtual_clock.so" "$work/virtual_clock.c" -ldl
run_frames() {  # NAME ARGS...: run with the virtual clock, print the hash of the frames
  local name=$1
  shift
  LD_PRELOAD="$work/virtual_clock.so" "$bin" run --duration 20 --can-log "$work/$name.log" \
    --calibration "$work/none.cal" "$@" >/dev/null 2>&1
  sed -E 's/^\([0-9.]+\) //' "$work/$name.log" >"$work/$name.frames"
  printf '%-40s %s (%s frames)\n' "run --can-log $name" "$(hash "$work/$name.frames")" "$(wc -l <"$work/$name.frames")"
}
turn=(--sensors sim:turn --straight-s 3 --turn-s 8 --heading-deg 30)
run_frames canaerospace-turn --profile canaerospace "${turn[@]}"
run_frames canfix-turn --profile canfix "${turn[@]}"
run_frames canaerospace-turn-position --profile canaerospace "${turn[@]}" --lat 47.4 --lon 8.5 --year 2027.0
run_frames canfix-cruise-replay --profile canfix --sensors "replay:$work/cruise.csv"
