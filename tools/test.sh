#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh test
tools/build.sh build
cd build
ctest --output-on-failure -j"$(nproc)"
