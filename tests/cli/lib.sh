# Sourced by the tests/cli scripts: a work folder removed on exit, pass/fail
# counters and the checks they share. Needs $DATNAV (the datnav binary).
: "${DATNAV:?path of the datnav binary}"
export LP_NUM_THREADS=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0
ok() { passed=$((passed + 1)); }
bad() { failed=$((failed + 1)); echo "FAIL: $*"; }

# expect_fail NAME PATTERN CMD...: exit 1, stderr one line containing PATTERN.
expect_fail() {
  local name=$1 pattern=$2
  shift 2
  "$@" >"$work/out" 2>"$work/err"
  local rc=$?
  if [ $rc -ne 1 ]; then bad "$name: exit $rc, expected 1"; cat "$work/err"; return; fi
  if ! grep -qF -- "$pattern" "$work/err"; then bad "$name: stderr lacks '$pattern':"; cat "$work/err"; return; fi
  if [ "$(wc -l <"$work/err")" -ne 1 ]; then bad "$name: not one message"; cat "$work/err"; return; fi
  ok
}

# small_library: two builtin bathrooms and 8 test episodes in $work/lib, $work/e.json.gz.
small_library() {
  "$DATNAV" gen-scenes --out "$work/lib" --types bathroom --floorplans 22,24 --pack builtin \
    --seed 0 --quiet >/dev/null || { echo "FAIL: gen-scenes"; exit 1; }
  "$DATNAV" gen-episodes --scenes "$work/lib" --split test --per-type 8 --seed 1 \
    --out "$work/e.json.gz" >/dev/null || { echo "FAIL: gen-episodes"; exit 1; }
}

# finish NAME: prints the counts and exits non-zero when a check failed.
finish() {
  echo "$1: $passed passed, $failed failed"
  [ "$failed" -eq 0 ]
  exit
}
