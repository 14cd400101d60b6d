#!/usr/bin/env bash
# datnav show and datnav video end to end: figures, a contact sheet, a
# comparison whose first differing step is computed here from the records,
# replayed and live videos whose frame counts follow from the records, and
# every bad input (one message, exit 1, no file left behind).
set -u
. "$(dirname "$0")/lib.sh"
# no_leftovers NAME: nothing but the inputs in $work/out-dir.
no_leftovers() {
  if [ -n "$(ls -A "$work/outdir")" ]; then bad "$1: left $(ls -A "$work/outdir")"; else ok; fi
}
png() { [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]; }

"$DATNAV" gen-scenes --out "$work/lib" --types bathroom --floorplans 22,24 --pack builtin --seed 0 \
  --quiet >/dev/null || { echo "FAIL: gen-scenes"; exit 1; }
# The same scene ids laid out differently: records of lib do not belong here.
"$DATNAV" gen-scenes --out "$work/other" --types bathroom --floorplans 22 --pack builtin --seed 7 \
  --quiet >/dev/null || { echo "FAIL: gen-scenes other"; exit 1; }
"$DATNAV" gen-episodes --scenes "$work/lib" --split test --per-type 6 --seed 1 \
  --out "$work/e.json.gz" >/dev/null || { echo "FAIL: gen-episodes"; exit 1; }
for agent in random oracle; do
  "$DATNAV" eval --scenes "$work/lib" --episodes "$work/e.json.gz" --agent $agent --size 64 \
    --quiet --out "$work/$agent.jsonl" 2>/dev/null || { echo "FAIL: eval $agent"; exit 1; }
done

# Facts from the records, computed here.
read -r failure failure_len < <(python3 -c '
import json, sys
rs = sorted((json.loads(l) for l in open(sys.argv[1])), key=lambda r: r["episode_id"])
r = [r for r in rs if not r["success"]][0]
print(r["episode_id"], r["L"])' "$work/random.jsonl")
read -r success success_len < <(python3 -c '
import json, sys
rs = sorted((json.loads(l) for l in open(sys.argv[1])), key=lambda r: r["episode_id"])
print(rs[0]["episode_id"], rs[0]["L"])' "$work/oracle.jsonl")
differing=$(python3 -c '
import json, sys
a = {json.loads(l)["episode_id"]: json.loads(l)["actions"] for l in open(sys.argv[1])}
b = {json.loads(l)["episode_id"]: json.loads(l)["actions"] for l in open(sys.argv[2])}
x, y = a[sys.argv[3]], b[sys.argv[3]]
k = next((i + 1 for i in range(min(len(x), len(y))) if x[i] != y[i]), 0)
print(k if k or len(x) == len(y) else min(len(x), len(y)) + 1)' \
  "$work/oracle.jsonl" "$work/random.jsonl" "$failure")

# Figures.
"$DATNAV" show "$work/random.jsonl" --scenes "$work/lib" --episode "$failure" --out "$work/f.png" \
  >/dev/null && png "$work/f.png" && ok || bad "show failure"
"$DATNAV" show "$work/oracle.jsonl" --scenes "$work/lib" --episode "$success" --seen gt \
  --pixels-per-metre 60 --out "$work/s.png" >/dev/null && png "$work/s.png" && ok || bad "show success"
"$DATNAV" show "$work/random.jsonl" --scenes "$work/lib" --episodes 4 --pick random --seed 3 \
  --out "$work/sheet.png" >"$work/sheet.out" && png "$work/sheet.png" &&
  grep -q "^4 episodes" "$work/sheet.out" && ok || bad "contact sheet"
# What the detector saw: views beside the map make the figure wider.
width() { python3 -c 'import struct, sys; print(struct.unpack(">I", open(sys.argv[1], "rb").read()[16:20])[0])' "$1"; }
"$DATNAV" show "$work/oracle.jsonl" --scenes "$work/lib" --episode "$success" --out "$work/plain.png" \
  >/dev/null || bad "show without --detector"
"$DATNAV" show "$work/oracle.jsonl" --scenes "$work/lib" --episode "$success" --detector oracle \
  --render-size 64 --out "$work/det.png" >/dev/null && png "$work/det.png" &&
  [ "$(width "$work/det.png")" -gt "$(width "$work/plain.png")" ] && ok || bad "show --detector oracle"
"$DATNAV" show "$work/oracle.jsonl" --scenes "$work/lib" --episode "$success" \
  --detector noisy:miss=1,fp=0 --render-size 64 --out "$work/never.png" >/dev/null &&
  png "$work/never.png" && ok || bad "show --detector that never sees"
# Deterministic: the same command gives the same bytes.
"$DATNAV" show "$work/random.jsonl" --scenes "$work/lib" --episode "$failure" --out "$work/f2.png" \
  >/dev/null && cmp -s "$work/f.png" "$work/f2.png" && ok || bad "show is not deterministic"
"$DATNAV" show "$work/oracle.jsonl" --scenes "$work/lib" --episode "$failure" \
  --compare "$work/random.jsonl" --out "$work/cmp.png" >"$work/cmp.out" && png "$work/cmp.png" &&
  grep -qx "episode $failure: first differing step $differing" "$work/cmp.out" && ok ||
  { bad "compare: expected first differing step $differing"; cat "$work/cmp.out"; }

# Videos: L + 1 frames (the start and one per action).
"$DATNAV" video "$work/random.jsonl" --scenes "$work/lib" --episode "$failure" --size 64 \
  --render-size 64 --out "$work/ep.mp4" --frames "$work/frames" >"$work/video.out" 2>"$work/video.err" &&
  [ -s "$work/ep.mp4" ] && [ "$(ls "$work/frames" | wc -l)" -eq $((failure_len + 1)) ] &&
  grep -q "($((failure_len + 1)) frames" "$work/video.out" && ! grep -q note "$work/video.err" && ok ||
  { bad "video replay"; cat "$work/video.out" "$work/video.err"; }
"$DATNAV" video --scenes "$work/lib" --episodes "$work/e.json.gz" --agent oracle --episode "$success" \
  --size 64 --frames "$work/live" >"$work/live.out" 2>&1 &&
  [ "$(ls "$work/live" | wc -l)" -eq $((success_len + 1)) ] && grep -q "success, L $success_len" "$work/live.out" &&
  ok || { bad "live video"; cat "$work/live.out"; }
# Replaying the oracle's eval record and playing the oracle live give the same MP4 bytes
# (same poses, camera heights, detector rows and captions).
"$DATNAV" video "$work/oracle.jsonl" --scenes "$work/lib" --episode "$success" --size 64 --render-size 64 \
  --out "$work/oracle_replay.mp4" >/dev/null 2>&1 &&
  "$DATNAV" video --scenes "$work/lib" --episodes "$work/e.json.gz" --agent oracle --episode "$success" \
    --size 64 --out "$work/oracle_live.mp4" >/dev/null 2>&1 &&
  cmp -s "$work/oracle_replay.mp4" "$work/oracle_live.mp4" && ok || bad "oracle replay != live"

# A DAT agent live (LibTorch builds only): the shipped checkpoint played live gives the same
# MP4 bytes as the replay of its eval record (same seed, its own 300 px renders; the
# live run follows the detector the checkpoint records, the replay is told the run's).
if grep -qE '^ +dat-init ' <<<"$("$DATNAV" --help)"; then
  models=$(cd "$(dirname "$0")/../../models" && pwd)
  first=$(python3 -c 'import gzip, json, sys; print(json.load(gzip.open(sys.argv[1]))["episodes"][0]["episode_id"])' \
    "$work/e.json.gz")
  python3 -c 'import gzip, json, sys
d = json.load(gzip.open(sys.argv[1])); d["episodes"] = d["episodes"][:1]
json.dump(d, gzip.open(sys.argv[2], "wt"))' "$work/e.json.gz" "$work/one.json.gz"
  "$DATNAV" eval --scenes "$work/lib" --episodes "$work/one.json.gz" --agent "dat:$models/dat-cpu.pt" --seed 1 \
    --quiet --out "$work/dat.jsonl" 2>/dev/null &&
    "$DATNAV" video "$work/dat.jsonl" --scenes "$work/lib" --episode "$first" --detector learned --out "$work/replay.mp4" \
      >/dev/null 2>"$work/dat.err" &&
    "$DATNAV" video --scenes "$work/lib" --episodes "$work/one.json.gz" --agent "dat:$models/dat-cpu.pt" \
      --seed 1 --episode "$first" --out "$work/live.mp4" >/dev/null 2>>"$work/dat.err" &&
    cmp -s "$work/replay.mp4" "$work/live.mp4" && ok || { bad "DAT live video != replay"; cat "$work/dat.err"; }
else
  echo "show/video: no dat-init command (built without LibTorch): live DAT video skipped"
fi

# Bad input: one message, exit 1, nothing written.
mkdir -p "$work/outdir"
S=("$DATNAV" show "$work/random.jsonl" --scenes "$work/lib")
expect_fail "unknown episode" "has no episode \"nope\"" "${S[@]}" --episode nope --out "$work/outdir/x.png"
no_leftovers "unknown episode"
expect_fail "another scene library" "another scene library" \
  "$DATNAV" show "$work/random.jsonl" --scenes "$work/other" --episode "$failure" --out "$work/outdir/x.png"
no_leftovers "another scene library"
expect_fail "missing scene library" "$work/nolib" \
  "$DATNAV" show "$work/random.jsonl" --scenes "$work/nolib" --episode "$failure" --out "$work/outdir/x.png"
rm -rf "$work/lib2" && cp -r "$work/lib" "$work/lib2" && rm -rf "$work/lib2/bathroom_24"
python3 -c '
import json, sys
rs = [json.loads(l) for l in open(sys.argv[1])]
print(next(r["episode_id"] for r in rs if r["scene_id"] == "bathroom_24"))' "$work/random.jsonl" >"$work/id24"
expect_fail "missing scene" "scene bathroom_24 is not in the scene library" \
  "$DATNAV" show "$work/random.jsonl" --scenes "$work/lib2" --episode "$(cat "$work/id24")" --out "$work/outdir/x.png"
no_leftovers "missing scene"
expect_fail "unwritable output" "folder $work/outdir/no does not exist" "${S[@]}" --episode "$failure" \
  --out "$work/outdir/no/x.png"
expect_fail "output under a file" "is not a folder" "${S[@]}" --episode "$failure" \
  --out "$work/f.png/x.png"
expect_fail "not a PNG name" "name the file *.png" "${S[@]}" --episode "$failure" --out "$work/outdir/x.jpg"
no_leftovers "not a PNG name"
expect_fail "bad pick" "--pick" "${S[@]}" --episodes 3 --pick worst --out "$work/outdir/x.png"
grep -v "\"$failure\"" "$work/random.jsonl" >"$work/part.jsonl"
expect_fail "compare unknown episode" "part.jsonl: has no episode" "$DATNAV" show "$work/oracle.jsonl" \
  --scenes "$work/lib" --episode "$failure" --compare "$work/part.jsonl" --out "$work/outdir/x.png"
no_leftovers "compare"
V=("$DATNAV" video "$work/random.jsonl" --scenes "$work/lib" --size 64)
expect_fail "video unknown episode" "has no episode" "${V[@]}" --episode nope --out "$work/outdir/x.mp4"
expect_fail "video another scene library" "another scene library" "$DATNAV" video "$work/random.jsonl" \
  --scenes "$work/other" --episode "$failure" --out "$work/outdir/x.mp4"
expect_fail "video unwritable output" "does not exist" "${V[@]}" --episode "$failure" --out "$work/outdir/no/x.mp4"
expect_fail "video not an MP4 name" "MP4" "${V[@]}" --episode "$failure" --out "$work/outdir/x.avi"
expect_fail "video live unknown episode" "has no episode" "$DATNAV" video --scenes "$work/lib" \
  --episodes "$work/e.json.gz" --agent oracle --episode nope --out "$work/outdir/x.mp4"
expect_fail "video live bad agent" "walker" "$DATNAV" video --scenes "$work/lib" \
  --episodes "$work/e.json.gz" --agent walker --episode "$success" --out "$work/outdir/x.mp4"
expect_fail "show --detector on a sheet" "--detector needs --episode" "$DATNAV" show \
  "$work/random.jsonl" --scenes "$work/lib" --episodes 2 --detector oracle --out "$work/outdir/x.png"
expect_fail "show bad --detector" '--detector "perfect"' "$DATNAV" show "$work/random.jsonl" \
  --scenes "$work/lib" --episode "$failure" --detector perfect --out "$work/outdir/x.png"
no_leftovers "video"

finish show/video
