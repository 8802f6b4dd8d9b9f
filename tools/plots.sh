#!/usr/bin/env bash
# Redraws the application note's figures from our own code into docs/figures/ (committed PNGs).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh build
dpkg-query -W -f='${Status}' python3-matplotlib 2>/dev/null | grep -q "install ok installed" ||
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-matplotlib; }
tools/build.sh build
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
bin=build/bin
$bin/figure_data fig4 "$work/fig4.csv"
$bin/figure_data fig14 "$work/fig14.csv"
$bin/figure_data budget "$work/budget.csv"
$bin/figure_data iron "$work/iron.csv"
$bin/strapdown simulate --profile turn --speed-kt 100 --turn-rate-deg-s 3 --straight-s 20 --turn-s 40 \
  --duration 90 --dip-deg 60 --output "$work/turn_sensors.csv" --truth "$work/turn_truth.csv"
$bin/strapdown replay --input "$work/turn_sensors.csv" --output "$work/turn_solution.csv"
/usr/bin/python3 tools/plots.py "$work" docs/figures
