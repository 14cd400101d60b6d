#!/usr/bin/env bash
# The README's second command: install, build, and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
bash tools/build.sh -DDATNAV_BUILD_TESTS=ON
cd build
ctest --output-on-failure -j "${JOBS:-2}"
