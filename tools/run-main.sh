#!/usr/bin/env bash
# The README's first command: install, build, and run the main job on the
# built-in default data: a small scene set, test episodes, and the random agent,
# the shipped baseline and DAT checkpoints (models/, trained by
# `datnav reproduce --budget quick`, docs/dat.md) and the oracle evaluated with
# rendering through the shipped learned detector, then the paper's SOTA and
# phase tables.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
bash tools/build.sh
D=./build/tools/datnav
OUT="${DATNAV_OUT:-out}"
rm -rf "$OUT/main"
# The test-split floorplans 22 and 24 of every room type from the scene library
# (Sweet Home 3D models when sweethome3d-furniture is installed, else primitives).
$D gen-scenes --out "$OUT/main/scenes" --floorplans 22,24 --seed 0
$D scene-info "$OUT/main/scenes/kitchen_22"
$D path "$OUT/main/scenes/living_room_22" --to Television
$D gen-episodes --scenes "$OUT/main/scenes" --split test --per-type 50 --seed 1 --out "$OUT/main/test.json.gz"
# Every agent sees through the shipped learned detector (models/detector-cpu.pt),
# the paper's conditions; --detector oracle gives the instance mask's exact boxes.
for agent in random oracle; do
  $D eval --scenes "$OUT/main/scenes" --episodes "$OUT/main/test.json.gz" --agent $agent --workers 2 \
    --seed 1 --detector learned --out "$OUT/main/$agent.jsonl"
done
for model in baseline dat; do
  # The checkpoint records its image size (300 px) and its detector (learned); eval follows both.
  $D eval --scenes "$OUT/main/scenes" --episodes "$OUT/main/test.json.gz" \
    --agent "dat:models/$model-cpu.pt" --workers 2 --seed 1 --out "$OUT/main/$model.jsonl"
done
$D metrics "$OUT/main/dat.jsonl"
runs=(--run Random="$OUT/main/random.jsonl" --run Baseline="$OUT/main/baseline.jsonl"
      --run DAT="$OUT/main/dat.jsonl" --run Oracle="$OUT/main/oracle.jsonl")
$D table --kind sota "${runs[@]}"
$D table --kind phase "${runs[@]}"
# Pictures: a trajectory figure (datnav show) and a video (datnav video) of one success
# and one failure of each agent, the plots and the metrics on one page (docs/pictures.md).
$D report --scenes "$OUT/main/scenes" --out "$OUT/main/report" --detector learned \
  Random="$OUT/main/random.jsonl" Baseline="$OUT/main/baseline.jsonl" DAT="$OUT/main/dat.jsonl" \
  Oracle="$OUT/main/oracle.jsonl"
