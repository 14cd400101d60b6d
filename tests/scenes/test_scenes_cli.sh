#!/usr/bin/env bash
# gen-scenes and scene-stats end to end, including every bad-input exit path:
# each must fail with one clear message and a non-zero exit, and leave no
# half-written room behind.
set -u
DATNAV=${DATNAV:?set DATNAV to the datnav binary}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
failures=0

expect_fail() {  # expect_fail "what" "message part" command...
  local what=$1 needle=$2
  shift 2
  if "$@" >"$TMP/out" 2>"$TMP/err"; then
    echo "FAIL: $what exited 0"; failures=$((failures + 1)); return
  fi
  if ! grep -q -- "$needle" "$TMP/err"; then
    echo "FAIL: $what: expected '$needle' in stderr, got:"; cat "$TMP/err"; failures=$((failures + 1))
  fi
}

expect_fail "unknown room type" 'unknown room type "garage"' \
  "$DATNAV" gen-scenes --out "$TMP/a" --types kitchen,garage --pack builtin
expect_fail "floorplan out of range" 'out of range (floorplans are 1-30)' \
  "$DATNAV" gen-scenes --out "$TMP/a" --floorplans 25-31 --pack builtin
expect_fail "malformed floorplans" 'is not a number or a range' \
  "$DATNAV" gen-scenes --out "$TMP/a" --floorplans 1-x --pack builtin
[ -e "$TMP/a" ] && ls "$TMP/a" | grep -q . && { echo "FAIL: rooms written after bad flags"; failures=$((failures + 1)); }
touch "$TMP/file"
expect_fail "unwritable output folder" 'cannot create the output folder' \
  "$DATNAV" gen-scenes --out "$TMP/file/lib" --pack builtin --floorplans 1
expect_fail "missing asset archives" 'no Sweet Home 3D furniture archives' \
  "$DATNAV" gen-scenes --out "$TMP/b" --pack sh3d --assets "$TMP/none" --floorplans 1
mkdir -p "$TMP/corrupt"
echo "not a zip" >"$TMP/corrupt/Broken.sh3f"
expect_fail "corrupt asset archive" 'Broken.sh3f: not a zip archive' \
  "$DATNAV" gen-scenes --out "$TMP/c" --pack sh3d --assets "$TMP/corrupt" --floorplans 1
for d in b c; do
  if [ -e "$TMP/$d" ] && ls -A "$TMP/$d" | grep -q .; then
    echo "FAIL: something was written to $d after a bad asset folder"; failures=$((failures + 1))
  fi
done
expect_fail "scene-stats of a missing folder" 'not a folder' "$DATNAV" scene-stats "$TMP/nothing"
mkdir -p "$TMP/empty"
expect_fail "scene-stats of an empty folder" 'no scene folders' "$DATNAV" scene-stats "$TMP/empty"

# A small library, twice with the same seed: byte-identical; stats pass.
"$DATNAV" gen-scenes --out "$TMP/lib1" --pack builtin --floorplans 1,22 --seed 3 --quiet >/dev/null ||
  { echo "FAIL: gen-scenes"; failures=$((failures + 1)); }
"$DATNAV" gen-scenes --out "$TMP/lib2" --pack builtin --floorplans 1,22 --seed 3 --quiet --jobs 1 >/dev/null
diff -r "$TMP/lib1" "$TMP/lib2" >/dev/null || { echo "FAIL: same seed, different bytes"; failures=$((failures + 1)); }
[ "$(ls "$TMP/lib1" | wc -l)" = 8 ] || { echo "FAIL: expected 8 rooms"; ls -a "$TMP/lib1"; failures=$((failures + 1)); }
ls -A "$TMP/lib1" | grep -q '^\.' && { echo "FAIL: temporary folders left"; failures=$((failures + 1)); }
"$DATNAV" scene-stats "$TMP/lib1" >"$TMP/stats" || { echo "FAIL: scene-stats exit"; cat "$TMP/stats"; failures=$((failures + 1)); }
grep -q "every target present and visible" "$TMP/stats" || { echo "FAIL: scene-stats verdict"; failures=$((failures + 1)); }
grep -q "^kitchen .* 15.0/15" "$TMP/stats" || { echo "FAIL: kitchen targets"; cat "$TMP/stats"; failures=$((failures + 1)); }
"$DATNAV" scene-stats "$TMP/lib1" --json | grep -q '"split": "test"' || { echo "FAIL: stats json split"; failures=$((failures + 1)); }
# A room whose target was removed is reported, with a non-zero exit.
python3 - "$TMP/lib1/bathroom_01/scene.json" <<'PY' || exit 1
import json, sys
p = sys.argv[1]; d = json.load(open(p))
d["objects"] = [o for o in d["objects"] if o["category"] != "GarbageCan"]
json.dump(d, open(p, "w"))
PY
expect_fail_out() { if "$@" >"$TMP/out" 2>&1; then echo "FAIL: $* exited 0"; failures=$((failures + 1)); fi; }
expect_fail_out "$DATNAV" scene-stats "$TMP/lib1"
grep -q "missing target: bathroom_01 GarbageCan" "$TMP/out" || { echo "FAIL: missing target not reported"; cat "$TMP/out"; failures=$((failures + 1)); }

# Apartments: floorplans 1-89 alone, 1-30 beside single rooms; same seed,
# same bytes; scene-stats counts them as their own type.
expect_fail "apartment floorplan out of range" 'out of range (floorplans are 1-89)' \
  "$DATNAV" gen-scenes --out "$TMP/d" --types apartment --floorplans 90 --pack builtin
expect_fail "apartment beside rooms past 30" 'out of range (floorplans are 1-30)' \
  "$DATNAV" gen-scenes --out "$TMP/d" --types apartment,kitchen --floorplans 40 --pack builtin
"$DATNAV" gen-scenes --out "$TMP/apt1" --types apartment --pack builtin --floorplans 77 --seed 2 --quiet >"$TMP/apt_out" ||
  { echo "FAIL: gen-scenes apartment"; cat "$TMP/apt_out"; failures=$((failures + 1)); }
grep -q "wrote 1 scenes" "$TMP/apt_out" || { echo "FAIL: apartment summary"; cat "$TMP/apt_out"; failures=$((failures + 1)); }
"$DATNAV" gen-scenes --out "$TMP/apt2" --types apartment --pack builtin --floorplans 77 --seed 2 --quiet >/dev/null
diff -r "$TMP/apt1" "$TMP/apt2" >/dev/null || { echo "FAIL: apartment: same seed, different bytes"; failures=$((failures + 1)); }
[ -f "$TMP/apt1/apartment_77/scene.json" ] || { echo "FAIL: apartment_77 not written"; ls -a "$TMP/apt1"; failures=$((failures + 1)); }
python3 - "$TMP/apt1/apartment_77/scene.json" <<'PY' || { echo "FAIL: apartment metadata"; failures=$((failures + 1)); }
import json, sys
m = json.load(open(sys.argv[1]))["metadata"]
assert m["room_type"] == "apartment" and m["split"] == "test", m
assert 5 <= len(m["rooms"]) <= 8 and len(m["doorways"]) >= len(m["rooms"]) - 1, m
PY
"$DATNAV" scene-stats "$TMP/apt1" >"$TMP/apt_stats" || { echo "FAIL: apartment scene-stats"; cat "$TMP/apt_stats"; failures=$((failures + 1)); }
grep -qE "^apartment +1 .* 13.0/13 " "$TMP/apt_stats" || { echo "FAIL: apartment row (RoboTHOR's 13 targets)"; cat "$TMP/apt_stats"; failures=$((failures + 1)); }

# --textures on (the default) | off: plain shells and no embedded images with
# off, the same layouts either way, for single rooms and apartments alike.
expect_fail "bad --textures" '--textures' \
  "$DATNAV" gen-scenes --out "$TMP/e" --pack builtin --floorplans 1 --textures maybe
"$DATNAV" gen-scenes --help | grep -q -- "--textures" || { echo "FAIL: --textures not in --help"; failures=$((failures + 1)); }
"$DATNAV" gen-scenes --out "$TMP/plain" --pack builtin --types kitchen,bathroom --floorplans 1 --seed 3 --quiet --textures off >/dev/null &&
  "$DATNAV" gen-scenes --out "$TMP/plain" --pack builtin --types apartment --floorplans 77 --seed 2 --quiet --textures off >/dev/null ||
  { echo "FAIL: gen-scenes --textures off"; failures=$((failures + 1)); }
python3 - "$TMP" <<'PY' || { echo "FAIL: --textures on/off"; failures=$((failures + 1)); }
import glob, json, os, struct, sys
tmp = sys.argv[1]
def images(folder):  # embedded images over the folder's GLBs
    n = 0
    for path in glob.glob(os.path.join(folder, "**", "*.glb"), recursive=True):
        data = open(path, "rb").read()
        length, kind = struct.unpack_from("<II", data, 12)
        n += len(json.loads(data[20:20 + length]).get("images", []))
    return n
for on, off in [("lib2/kitchen_01", "plain/kitchen_01"), ("lib2/bathroom_01", "plain/bathroom_01"),
                ("apt1/apartment_77", "plain/apartment_77")]:
    a = json.load(open(os.path.join(tmp, on, "scene.json")))
    b = json.load(open(os.path.join(tmp, off, "scene.json")))
    rooms_a = a["metadata"].get("rooms", [a["metadata"]])
    rooms_b = b["metadata"].get("rooms", [b["metadata"]])
    assert all(r["floor_texture"] and r["wall_texture"] for r in rooms_a), (on, rooms_a)
    assert all(r["floor_texture"] == "" and r["wall_texture"] == "" for r in rooms_b), (off, rooms_b)
    assert images(os.path.join(tmp, on)) >= 2 * len(rooms_a), on
    assert images(os.path.join(tmp, off)) == 0, off
    pose = lambda d: [(o["id"], [round(x, 4) for k in ("position", "rotation") for x in o["transform"][k]])
                      for o in d["objects"]]
    assert pose(a) == pose(b), on + ": another layout without textures"
PY

if [ "$failures" -ne 0 ]; then echo "$failures failure(s)"; exit 1; fi
echo "all scene CLI checks passed"
