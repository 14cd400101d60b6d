#!/usr/bin/env bash
# Runs datnav metrics --json and the independent Python implementation on the
# same files: the hand-made results and a real run of random and oracle agents.
set -euo pipefail
here=$1
: "${DATNAV:?}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
check() {
  "$DATNAV" metrics --json "$@" >"$work/m.json"
  python3 "$here/metrics_check.py" "$work/m.json" "$@"
}
check "$here/hand_results.jsonl"
check "$here/hand_results.jsonl" "$here/hand_results_seed2.jsonl"
"$DATNAV" make-scene --out "$work/scenes/living_room_22" >/dev/null
"$DATNAV" make-scene --out "$work/scenes/living_room_24" --width 5 --depth 7 >/dev/null
"$DATNAV" gen-episodes --scenes "$work/scenes" --split test --per-type 30 --seed 2 --out "$work/e.json.gz" >/dev/null
for agent in random oracle; do
  "$DATNAV" eval --scenes "$work/scenes" --episodes "$work/e.json.gz" --agent $agent --out "$work/$agent.jsonl" \
    --workers 2 --size 64 --quiet 2>/dev/null
  check "$work/$agent.jsonl"
done
