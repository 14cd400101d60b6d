#!/usr/bin/env bash
# End-to-end checks of the datnav CLI: real files, JSON output, and every
# bad-input path (one clear message naming the file, non-zero exit, no crash).
set -u
: "${DATNAV:?path of the datnav binary}"
: "${DATNAV_SHARED_DIR:?path of ../shared}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0

ok() { passed=$((passed + 1)); }
bad() { failed=$((failed + 1)); echo "FAIL: $*"; }

# expect_fail NAME PATTERN CMD...: non-zero exit (not a signal), stderr contains PATTERN.
expect_fail() {
  local name=$1 pattern=$2
  shift 2
  "$@" >"$work/out" 2>"$work/err"
  local rc=$?
  if [ $rc -eq 0 ]; then bad "$name: exit 0"; return; fi
  if [ $rc -ge 128 ]; then bad "$name: crashed with signal $((rc - 128))"; return; fi
  if ! grep -qF -- "$pattern" "$work/err"; then bad "$name: stderr lacks '$pattern':"; cat "$work/err"; return; fi
  if [ "$(wc -l <"$work/err")" -gt 3 ]; then bad "$name: more than one clear message"; cat "$work/err"; return; fi
  ok
}

# The default scene: summary, JSON, path.
"$DATNAV" make-scene --out "$work/room" >/dev/null || bad "make-scene"
"$DATNAV" scene-info "$work/room" >"$work/info" && grep -q "reachable" "$work/info" && ok || bad "scene-info"
"$DATNAV" scene-info "$work/room" --json >"$work/info.json" || bad "scene-info --json"
python3 - "$work/info.json" <<'PY' && ok || bad "scene-info JSON content"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["room_type"] == "living_room"
assert j["reachable_states"] == 16 * j["reachable_positions"] > 0
targets = [c for c in j["categories"] if c["target"]]
assert len(targets) == 10 and all(c["visible"] for c in targets), targets
assert j["missing_targets"] == []
PY
"$DATNAV" path "$work/room" --from 3.0,1.5,0,0 --to Television --json >"$work/path.json" || bad "path"
python3 - "$work/path.json" <<'PY' && ok || bad "path JSON content"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["actions"][-1] == "Done"
assert j["optimal_actions"] == len(j["actions"]) >= 2
moves = j["actions"].count("MoveAhead")
assert 0.25 * moves - 1e-9 <= j["length_m"] <= 0.25 * 2 ** 0.5 * moves + 1e-9
PY

# A real bare mesh from another project, z-up.
"$DATNAV" scene-info "$DATNAV_SHARED_DIR/assets/simple_room.glb" --up z >"$work/simple" && grep -q "triangles  84" "$work/simple" && ok || bad "bare mesh"

# render: both sides drawn by default; --cull-back-faces culls the back faces
# of the room's closed boxes.
"$DATNAV" render "$work/room" --pose 3,4.5,270,0 --size 64 >"$work/r0" &&
  grep -q "(0 with back faces culled)" "$work/r0" && ok ||
  bad "render culls by default: $(cat "$work/r0")"
"$DATNAV" render "$work/room" --pose 3,4.5,270,0 --size 64 --cull-back-faces >"$work/r1" &&
  grep -qE "\([1-9][0-9]* with back faces culled\)" "$work/r1" && ok ||
  bad "render --cull-back-faces culls nothing: $(cat "$work/r1")"

# --help on every subcommand.
for c in scene-info path make-scene version; do
  "$DATNAV" "$c" --help >/dev/null && ok || bad "$c --help"
done

# Bad input.
expect_fail "missing scene" "$work/nope" "$DATNAV" scene-info "$work/nope"
echo '{"architecture": [' >"$work/bad.json"
expect_fail "malformed JSON" "bad.json: malformed JSON" "$DATNAV" scene-info "$work/bad.json"
mkdir -p "$work/m"
echo '{"architecture": [{"mesh": "gone.glb"}]}' >"$work/m/scene.json"
expect_fail "missing mesh" "gone.glb" "$DATNAV" scene-info "$work/m"
cp -r "$work/room" "$work/cat"
sed -i 's/"category": "Television"/"category": "Televsion"/' "$work/cat/scene.json"
expect_fail "unknown category" 'unknown category "Televsion" (did you mean "Television"?)' "$DATNAV" scene-info "$work/cat"
printf 'v 0 0 0\nv 1 0 0\nl 1 2\n' >"$work/lines.obj"
expect_fail "no triangles" "lines.obj" "$DATNAV" scene-info "$work/lines.obj"
python3 - "$work/nan.ply" <<'PY'
import struct, sys
h = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
open(sys.argv[1], "wb").write(h + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, float("nan"), 1) + struct.pack("<B3i", 3, 0, 1, 2))
PY
expect_fail "NaN vertices" "not finite" "$DATNAV" scene-info "$work/nan.ply"
expect_fail "start inside an obstacle" "inside an obstacle" "$DATNAV" scene-info "$work/room" --start 0.45,3.0
expect_fail "pose inside an obstacle" "not a reachable grid position" "$DATNAV" path "$work/room" --from 0.5,3.0,0,0 --to Television
expect_fail "pose off the grid" "grid" "$DATNAV" path "$work/room" --from 3.1,1.5,0,0 --to Television
expect_fail "bad rotation" "rotation" "$DATNAV" path "$work/room" --from 3.0,1.5,10,0 --to Television
expect_fail "unknown target" "Toastr" "$DATNAV" path "$work/room" --from 3.0,1.5,0,0 --to Toastr
expect_fail "absent target" "no object of category" "$DATNAV" path "$work/room" --from 3.0,1.5,0,0 --to Fridge
expect_fail "bad --up" "--up" "$DATNAV" scene-info "$work/room" --up x
expect_fail "bad --start" "--start" "$DATNAV" scene-info "$work/room" --start abc

# The DAT agent through the CLI (LibTorch builds only): an untrained checkpoint runs end to end.
# A build without LibTorch (DATNAV_WITH_TORCH=OFF) has no dat-init or train command: skipped.
help=$("$DATNAV" --help)
if grep -qE '^ +dat-init ' <<<"$help" && grep -qE '^ +train ' <<<"$help"; then
  "$DATNAV" dat-init --preset cpu --out "$work/dat.ckpt" >/dev/null && ok || bad "dat-init"
  "$DATNAV" gen-episodes --scenes "$work/set" --split test --per-type 4 --seed 1 --out "$work/e.json.gz" >/dev/null 2>&1 ||
    { mkdir -p "$work/set" && cp -r "$work/room" "$work/set/living_room_22" &&
      "$DATNAV" gen-episodes --scenes "$work/set" --split test --per-type 4 --seed 1 --out "$work/e.json.gz" >/dev/null; }
  "$DATNAV" eval --scenes "$work/set" --episodes "$work/e.json.gz" --agent "dat:$work/dat.ckpt" --size 64 --quiet \
    --out "$work/dat.jsonl" 2>/dev/null && [ "$(wc -l <"$work/dat.jsonl")" -eq 4 ] && ok || bad "eval dat:"
  printf 'garbage' >"$work/corrupt.ckpt"
  expect_fail "corrupt checkpoint" "corrupt.ckpt" "$DATNAV" eval --scenes "$work/set" --episodes "$work/e.json.gz" \
    --agent "dat:$work/corrupt.ckpt" --out "$work/dat2.jsonl"
else
  echo "skipped the DAT steps: this datnav was built without LibTorch (no dat-init / train command)"
fi

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
