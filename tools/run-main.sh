#!/usr/bin/env bash
# The README's first command: install, build, and run the main job on the
# built-in default data (a furnished default scene: its summary and a shortest path).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
bash tools/build.sh
OUT="${DATNAV_OUT:-out}"
./build/tools/datnav make-scene --out "$OUT/default_scene"
./build/tools/datnav scene-info "$OUT/default_scene"
./build/tools/datnav path "$OUT/default_scene" --from 3.0,1.5,0,0 --to Television
