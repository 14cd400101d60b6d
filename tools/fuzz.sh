#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz with clang into build-fuzz/ and
# runs each for a bounded time, starting from its seed corpus
# (tests/fuzz/corpus/NAME/, never written to: new inputs go to
# build-fuzz/corpus/NAME/). Prints executions per second and total executions
# per harness; an input that crashes is copied into tests/fuzz/crashes/NAME/,
# where ctest's fuzz_corpus_NAME runs it from then on.
#
#   bash tools/fuzz.sh [SECONDS_EACH (default 60)] [HARNESS...]
# Environment: JOBS (build jobs, default 1), CXX (default clang++).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
harnesses=("$@")
if [ ${#harnesses[@]} -eq 0 ]; then harnesses=(scene_json episodes results ply cache_json checkpoint_config); fi
cxx="${CXX:-clang++}"
if ! command -v "$cxx" >/dev/null; then
  echo "fuzz.sh: $cxx not found (Debian: apt-get install clang libclang-rt-14-dev)" >&2
  exit 1
fi
nice -n 19 cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER="$cxx" -DDATNAV_BUILD_FUZZ=ON \
  -DDATNAV_BUILD_TESTS=OFF -DDATNAV_WITH_TORCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
targets=()
for h in "${harnesses[@]}"; do targets+=("fuzz_$h"); done
nice -n 19 cmake --build build-fuzz -j "${JOBS:-1}" --target "${targets[@]}"

# The harnesses' scratch files go under build-fuzz/tmp; LeakSanitizer reports
# from system libraries are suppressed by tools/lsan.supp, nothing else.
export TMPDIR="$PWD/build-fuzz/tmp"
rm -rf "$TMPDIR"
mkdir -p "$TMPDIR"
export LSAN_OPTIONS="suppressions=$PWD/tools/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
status=0
for h in "${harnesses[@]}"; do
  work="build-fuzz/corpus/$h"
  artifacts="build-fuzz/artifacts/$h"
  log="build-fuzz/fuzz-$h.log"
  mkdir -p "$work" "$artifacts"
  rm -f "$artifacts"/* "$log"
  # libFuzzer stops at a crash: the crash is kept and the harness restarted
  # (from the grown corpus) until its time is spent. -timeout: an input slower
  # than 10 s is a finding (a hang).
  runs=0
  restarts=0
  start=$SECONDS
  while :; do
    left=$((seconds - (SECONDS - start)))
    [ "$left" -gt 0 ] || break
    rc=0
    nice -n 19 "build-fuzz/fuzz_$h" "$work" "tests/fuzz/corpus/$h" -max_total_time="$left" \
      -timeout=10 -rss_limit_mb=4096 -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="$artifacts/" >"$log.part" 2>&1 || rc=$?
    cat "$log.part" >>"$log"
    n=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log.part" | tail -1)
    runs=$((runs + ${n:-0}))
    if [ "$rc" -ne 0 ]; then
      status=1
      grep -m1 -E 'ai_assert|invariant broken|ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)' \
        "$log.part" | sed 's/^/  finding: /' || echo "  finding: exit $rc"
      restarts=$((restarts + 1))
      [ "$restarts" -lt 20 ] || break
    fi
  done
  rm -f "$log.part"
  elapsed=$((SECONDS - start))
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 || true)
  echo "fuzz_$h: $runs executions in $elapsed s, $((runs / (elapsed > 0 ? elapsed : 1))) exec/s," \
    "${cov:-cov: ?}, $restarts crash(es) (log $log)"
  shopt -s nullglob
  for f in "$artifacts"/*; do
    mkdir -p "tests/fuzz/crashes/$h"
    cp "$f" "tests/fuzz/crashes/$h/"
    echo "  kept: tests/fuzz/crashes/$h/$(basename "$f")"
  done
  shopt -u nullglob
done
exit $status
