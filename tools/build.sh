#!/usr/bin/env bash
# Configures and builds datnav into ./build (ccache when present, 2 jobs by default).
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="${JOBS:-2}"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@"
cmake --build build -j "$JOBS"
