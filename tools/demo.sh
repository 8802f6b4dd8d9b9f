#!/usr/bin/env bash
# Installs what is missing, builds, and runs the node's main job on its built-in simulated flight:
# straight and level, a standard-rate turn, and straight and level again, with the live line.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh build
tools/build.sh build
exec build/bin/strapdown run --duration "${STRAPDOWN_DEMO_SECONDS:-60}" "$@"
