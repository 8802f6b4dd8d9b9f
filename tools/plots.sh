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
# The turn in both modes and the AHRS against compass-only (the node's topology, in-process).
$bin/ahrs_data series "$work/ahrs_series.csv"
/usr/bin/python3 tools/plots.py "$work" docs/figures
