#!/usr/bin/env bash
# The README's second command: install, build, and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
# The build takes about 5 GiB and the tests write their temporaries under
# TMPDIR: say so up front when a disk is nearly full (the tests would fail
# later with "write failed (disk full?)").
for d in . "${TMPDIR:-/tmp}"; do
  free_kib=$(df -Pk "$d" | awk 'NR == 2 {print $4}')
  if [ "${free_kib:-0}" -lt $((8 * 1024 * 1024)) ]; then
    echo "run-tests: warning: only $((free_kib / 1024)) MiB free under $d; the build needs about 5 GiB and the suite writes temporaries under ${TMPDIR:-/tmp}" >&2
  fi
done
bash tools/install-deps.sh
bash tools/build.sh -DDATNAV_BUILD_TESTS=ON
cd build
ctest --output-on-failure -j "${JOBS:-2}"
