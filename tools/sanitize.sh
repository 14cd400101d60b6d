#!/usr/bin/env bash
# Builds every target, the LibTorch ones included, with AddressSanitizer and
# UndefinedBehaviorSanitizer (DATNAV_SANITIZE=ON) into build-asan/ and runs the
# whole ctest suite there. Any sanitizer report fails the test that produced
# it: UBSan halts on its first error, ASan on every error it finds, and
# LeakSanitizer reports leaks except those inside the system libraries named in
# tools/lsan.supp (nothing of datnav's own is suppressed).
#
#   bash tools/sanitize.sh [CTEST_ARGS...]     e.g. bash tools/sanitize.sh -R StateCache
# Environment: JOBS (build and test jobs, default 2).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
start=$SECONDS
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDATNAV_BUILD_TESTS=ON \
  -DDATNAV_SANITIZE=ON -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" >/dev/null
cmake --build build-asan -j "${JOBS:-2}"
built=$SECONDS
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_init_order=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$PWD/tools/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
status=0
(cd build-asan && ctest --output-on-failure -j "${JOBS:-2}" "$@") || status=$?
echo "sanitize.sh: build $((built - start)) s, tests $((SECONDS - built)) s, ctest exit $status"
exit "$status"
