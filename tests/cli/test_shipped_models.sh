#!/usr/bin/env bash
# The shipped checkpoints (models/baseline-cpu.pt, models/dat-cpu.pt, trained by
# `datnav reproduce --budget quick`, docs/dat.md) load and beat the random agent
# by a wide margin on a fixed set of test episodes, live (physics + EGL
# rendering at 300 px), in rooms of the test split they never saw.
set -u
: "${DATNAV:?path of the datnav binary}"
: "${MODELS:?the models/ folder}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export LP_NUM_THREADS=1
failed=0
bad() { failed=$((failed + 1)); echo "FAIL: $*"; }

"$DATNAV" gen-scenes --out "$work/lib" --types bathroom,kitchen --floorplans 22 --seed 0 --quiet \
  >/dev/null || { echo "FAIL: gen-scenes"; exit 1; }
"$DATNAV" gen-episodes --scenes "$work/lib" --split test --per-type 20 --seed 5 \
  --out "$work/test.json.gz" >/dev/null || { echo "FAIL: gen-episodes"; exit 1; }
sr() { /usr/bin/python3 -c "import json,sys; r=[json.loads(l) for l in open(sys.argv[1])]; \
assert len(r) == 40, len(r); print(round(100 * sum(x['success'] for x in r) / len(r)))" "$1"; }

"$DATNAV" eval --scenes "$work/lib" --episodes "$work/test.json.gz" --agent random --seed 1 \
  --workers 2 --quiet --out "$work/random.jsonl" 2>/dev/null || bad "eval random"
random_sr=$(sr "$work/random.jsonl")
for model in baseline-cpu dat-cpu; do
  [ -s "$MODELS/$model.pt" ] || { bad "$model.pt is not shipped"; continue; }
  # No --size: eval follows the size the checkpoint records (300).
  "$DATNAV" eval --scenes "$work/lib" --episodes "$work/test.json.gz" \
    --agent "dat:$MODELS/$model.pt" --seed 1 --workers 2 --quiet --out "$work/$model.jsonl" \
    2>"$work/$model.err" || { cat "$work/$model.err"; bad "eval $model"; continue; }
  model_sr=$(sr "$work/$model.jsonl")
  echo "$model: SR $model_sr% vs random $random_sr% on 40 live test episodes"
  [ "$model_sr" -ge $((random_sr + 30)) ] || bad "$model SR $model_sr% does not beat random $random_sr% by 30 points"
done
# The same records with one worker as with two: each worker's agent runs its
# own LibTorch forwards at the same time as the other's (a BLAS that is not safe
# for that changed a few records between runs; agent/dat/src/blas.cpp).
if [ -s "$work/dat-cpu.jsonl" ]; then
  "$DATNAV" eval --scenes "$work/lib" --episodes "$work/test.json.gz" \
    --agent "dat:$MODELS/dat-cpu.pt" --seed 1 --workers 1 --quiet --out "$work/dat-1.jsonl" \
    2>/dev/null || bad "eval dat-cpu with one worker"
  sorted() { sort "$1" | md5sum | cut -d' ' -f1; }
  [ "$(sorted "$work/dat-1.jsonl")" = "$(sorted "$work/dat-cpu.jsonl")" ] ||
    bad "dat-cpu's records with 1 worker differ from those with 2 workers"
fi
# A mismatched --size is refused, naming the trained size.
if "$DATNAV" eval --scenes "$work/lib" --episodes "$work/test.json.gz" \
     --agent "dat:$MODELS/dat-cpu.pt" --size 128 --quiet --out "$work/x.jsonl" 2>"$work/x.err"; then
  bad "eval at another --size than the checkpoint's was accepted"
fi
grep -q "300 x 300" "$work/x.err" || bad "size refusal does not name the trained size: $(cat "$work/x.err")"

[ "$failed" -eq 0 ] || { echo "$failed check(s) failed"; exit 1; }
echo "shipped models: all checks passed"
