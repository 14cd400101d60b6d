#!/usr/bin/env bash
# The README's first command: install, build, and run the main job on the
# built-in default data: a small scene set, test episodes, the random and
# oracle agents evaluated with rendering, and the paper-style table.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
bash tools/build.sh
D=./build/tools/datnav
OUT="${DATNAV_OUT:-out}"
rm -rf "$OUT/main" && mkdir -p "$OUT/main/scenes"
# Two test-split floorplans (22 and 24) of the built-in furnished room.
$D make-scene --out "$OUT/main/scenes/living_room_22"
$D make-scene --out "$OUT/main/scenes/living_room_24" --width 5 --depth 7
$D scene-info "$OUT/main/scenes/living_room_22"
$D path "$OUT/main/scenes/living_room_22" --from 3.0,1.5,0,0 --to Television
$D gen-episodes --scenes "$OUT/main/scenes" --split test --per-type 100 --seed 1 --out "$OUT/main/test.json.gz"
for agent in random oracle; do
  $D eval --scenes "$OUT/main/scenes" --episodes "$OUT/main/test.json.gz" --agent $agent --workers 2 \
    --seed 1 --out "$OUT/main/$agent.jsonl"
done
$D metrics "$OUT/main/random.jsonl"
$D table --kind sota --run Random="$OUT/main/random.jsonl" --run Oracle="$OUT/main/oracle.jsonl"
$D table --kind phase --run Random="$OUT/main/random.jsonl" --run Oracle="$OUT/main/oracle.jsonl"
