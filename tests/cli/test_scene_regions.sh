#!/usr/bin/env bash
# End-to-end checks of whole-building meshes: scene-info lists every floor
# region (area, level, indoor or outdoor, a start for --start), the default is
# the indoor floor, --start picks another region, --objects-from-nodes turns
# named nodes into objects, and bad flag combinations give one clear message.
# The house is tests/nav/test_nav_graph.cpp's make_house_on_terrain(), written
# as an OBJ: the areas below are worked out there by hand.
set -u
. "$(dirname "$0")/lib.sh"

python3 - "$work" <<'PY' || { echo "FAIL: writing the test meshes"; exit 1; }
import sys
work = sys.argv[1]
house = [
    ("Terrain", (-6.1, -0.2, -8.1), (14.1, 0.0, 12.1)),
    ("WallWest", (-0.1, 0.0, -0.1), (0.0, 2.5, 4.1)),
    ("WallEast", (7.25, 0.0, -0.1), (7.35, 2.5, 4.1)),
    ("WallSouth", (0.0, 0.0, -0.1), (7.25, 2.5, 0.0)),
    ("WallNorth", (0.0, 0.0, 4.0), (7.25, 2.5, 4.1)),
    ("Partition.001", (4.0, 0.0, 0.0), (4.25, 2.5, 1.5)),
    ("Partition.002", (4.0, 0.0, 2.5), (4.25, 2.5, 4.0)),
    ("Roof", (-0.1, 2.5, -0.1), (7.35, 2.6, 4.1)),
]
furniture = [
    ("Chair_1", (1.0, 0.0, 1.0), (1.5, 0.9, 1.5)),
    ("Fridge.001", (3.2, 0.0, 3.2), (3.9, 1.8, 3.9)),
]
faces = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
def write(name, boxes):
    lines, first = [], 1
    for node, a, b in boxes:
        lines.append("o " + node)
        for k in range(8):
            v = (b[0] if k & 1 else a[0], b[1] if k & 2 else a[1], b[2] if k & 4 else a[2])
            lines.append("v %g %g %g" % v)
        for f in faces:
            lines.append("f " + " ".join(str(first + i) for i in f))
        first += 8
    open(work + "/" + name, "w").write("\n".join(lines) + "\n")
write("house.obj", house)
write("furnished.obj", house + furniture)
PY

# Regions: the indoor floor (default), the larger terrain, the roof.
"$DATNAV" scene-info "$work/house.obj" --json >"$work/house.json" || bad "scene-info house --json"
python3 - "$work/house.json" <<'PY' && ok || bad "house regions"
import json, sys
j = json.load(open(sys.argv[1]))
r = j["regions"]
assert len(r) == 3, r
assert [x["cells"] for x in r] == [396, 5957, 510], r
assert [x["area_m2"] for x in r] == [24.75, 372.3125, 31.875], r
assert [x["indoor"] for x in r] == [True, False, False], r
assert [x["upper_level"] for x in r] == [False, False, True], r
assert [x["in_use"] for x in r] == [True, False, False], r
assert abs(r[0]["level_y"]) < 1e-3 and abs(r[1]["level_y"]) < 1e-3, r
assert abs(r[2]["level_y"] - 2.6) < 1e-3, r
assert r[0]["start"] is not None and r[1]["start"] is not None and r[2]["start"] is None, r
assert j["reachable_positions"] == 396, j["reachable_positions"]
open(sys.argv[1] + ".terrain_start", "w").write("%g,%g" % tuple(r[1]["start"]))
PY
"$DATNAV" scene-info "$work/house.obj" >"$work/house.txt" || bad "scene-info house"
grep -q "floor regions (3" "$work/house.txt" && grep -q "372.31" "$work/house.txt" && grep -q "in use" "$work/house.txt" && ok || { bad "scene-info house text"; cat "$work/house.txt"; }

# --start with the terrain's start point picks the terrain.
if [ -f "$work/house.json.terrain_start" ]; then
  start=$(cat "$work/house.json.terrain_start")
  "$DATNAV" scene-info "$work/house.obj" --start "$start" --json >"$work/terrain.json" || bad "scene-info --start $start"
  python3 - "$work/terrain.json" <<'PY' && ok || bad "terrain via --start"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["reachable_positions"] == 5957, j["reachable_positions"]
assert [x["in_use"] for x in j["regions"]] == [False, True, False], j["regions"]
PY
fi

# Named nodes become objects; the rest stays architecture.
"$DATNAV" scene-info "$work/furnished.obj" --objects-from-nodes --json >"$work/furnished.json" || bad "scene-info --objects-from-nodes"
python3 - "$work/furnished.json" <<'PY' && ok || bad "objects from nodes"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["objects"] == 2, j["objects"]
cats = {c["category"]: c for c in j["categories"]}
assert sorted(cats) == ["Chair", "Fridge"], cats
assert cats["Chair"]["instances"] == 1 and cats["Chair"]["target"], cats
assert cats["Chair"]["visible"] and cats["Fridge"]["visible"], cats
PY
"$DATNAV" scene-info "$work/furnished.obj" --json >"$work/plain.json" || bad "scene-info furnished"
python3 -c "import json,sys; assert json.load(open(sys.argv[1]))['objects'] == 0" "$work/plain.json" && ok || bad "without the flag no objects"

# Bad flag combinations and starts.
"$DATNAV" make-scene --out "$work/room" >/dev/null || bad "make-scene"
expect_fail "objects-from-nodes on a scene folder" "--objects-from-nodes" "$DATNAV" scene-info "$work/room" --objects-from-nodes
expect_fail "objects-from-nodes on a path" "bare mesh" "$DATNAV" path "$work/room" --objects-from-nodes --to Chair
expect_fail "malformed --start" "expected x,z" "$DATNAV" scene-info "$work/house.obj" --start 1
expect_fail "start inside a wall" "inside an obstacle" "$DATNAV" scene-info "$work/house.obj" --start 4.0,1.0

finish "scene regions"
