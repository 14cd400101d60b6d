#!/usr/bin/env bash
# --detector and --sample end to end (issue 24): one-line errors for bad specs,
# noisy and learned detectors change the detector's first sight but never the
# actions of a blind-to-detections agent, learned rows are the same with 1 and 2
# workers, a checkpoint is refused under another detector, DAT's argmax is the
# default and --sample changes its records; train-detector and eval-detector.
set -u
. "$(dirname "$0")/lib.sh"
: "${MODELS:?the models/ folder}"
small_library
lib="$work/lib"
eps="$work/e.json.gz"

for spec in "perfect" "noisy:miss=2" "noisy:blur=1" "learned:"; do
  expect_fail "eval --detector $spec" "--detector \"$spec\"" \
    "$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent random --detector "$spec" \
    --quiet --out "$work/bad.jsonl"
done
expect_fail "learned detector file missing" "no such detector file" \
  "$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent random --quiet \
  --detector "learned:$work/missing.pt" --out "$work/missing.jsonl"
[ ! -s "$work/missing.jsonl" ] && ok || bad "a refused run wrote records"

seen() { /usr/bin/python3 -c "import json,sys; print(' '.join(str(json.loads(l)['seen_step_detector']) for l in sorted(open(sys.argv[1]))))" "$1"; }
actions() { /usr/bin/python3 -c "import json,sys; print(' '.join(','.join(json.loads(l)['actions']) for l in sorted(open(sys.argv[1]))))" "$1"; }

"$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent random --seed 1 --size 96 --quiet \
  --out "$work/oracle.jsonl" 2>/dev/null || bad "eval oracle"
"$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent random --seed 1 --size 96 --quiet \
  --detector noisy:miss=0.9,fp=0 --out "$work/noisy.jsonl" 2>/dev/null || bad "eval noisy"
[ "$(actions "$work/oracle.jsonl")" = "$(actions "$work/noisy.jsonl")" ] && ok || bad "noisy changed random actions"
[ "$(seen "$work/oracle.jsonl")" != "$(seen "$work/noisy.jsonl")" ] && ok || bad "noisy:miss=0.9 changed no first sight"

# A tiny learned detector (train-detector end to end) on a train and a val
# bathroom, then eval-detector and eval with it.
"$DATNAV" gen-scenes --out "$work/dlib" --types bathroom --floorplans 1,21 --pack builtin \
  --seed 0 --quiet >/dev/null || bad "gen-scenes train/val"
"$DATNAV" train-detector --scenes "$work/dlib" --out "$work/det" --samples 16 --val-samples 8 \
  --epochs 2 --size 32 --width 4 --render-size 64 >"$work/td.out" 2>"$work/td.err"
if [ $? -eq 0 ] && [ -s "$work/det/detector.pt" ] && [ -s "$work/det/log.csv" ]; then ok; else
  bad "train-detector"; cat "$work/td.err"; fi
expect_fail "train-detector without train scenes" "no training-split scene" \
  "$DATNAV" train-detector --scenes "$lib" --out "$work/det2" --samples 4 --epochs 1 \
  --size 32 --render-size 32
expect_fail "train-detector on a finished run" "exists; choose another --out" \
  "$DATNAV" train-detector --scenes "$work/dlib" --out "$work/det" --samples 4 --epochs 1 \
  --size 32 --width 4 --render-size 64
"$DATNAV" eval-detector --scenes "$work/dlib" --split val --frames 8 --size 64 \
  --detector oracle --detector "learned:$work/det/detector.pt" --out "$work/det.md" \
  >"$work/ed.out" 2>"$work/ed.err"
if [ $? -eq 0 ] && grep -q "| oracle | 100.0 |" "$work/ed.out" && grep -q "learned:" "$work/det.md"; then
  ok; else bad "eval-detector"; cat "$work/ed.out" "$work/ed.err"; fi
for w in 1 2; do
  "$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent random --seed 1 --size 96 --quiet \
    --workers $w --detector "learned:$work/det/detector.pt" --out "$work/learned$w.jsonl" \
    2>"$work/l$w.err" || { bad "eval learned ($w workers)"; cat "$work/l$w.err"; }
done
cmp -s <(sort "$work/learned1.jsonl") <(sort "$work/learned2.jsonl") && ok || bad "learned records differ between 1 and 2 workers"
[ "$(seen "$work/oracle.jsonl")" != "$(seen "$work/learned1.jsonl")" ] && ok || bad "learned rows gave the oracle's first sights"

# The offline export carries the learned detector: its rows and its embedding
# in the DETR feature columns, exactly the cache's learned.h5.
"$DATNAV" cache --scenes "$lib" --out "$work/lcache" --size 96 --detector "learned:$work/det/detector.pt" \
  --quiet >/dev/null 2>"$work/lc.err" || { bad "cache --detector learned"; cat "$work/lc.err"; }
"$DATNAV" export-offline --cache "$work/lcache" --out "$work/lexport" --detector "learned:$work/det/detector.pt" \
  --quiet >/dev/null 2>"$work/le.err" || { bad "export-offline --detector learned"; cat "$work/le.err"; }
"$DATNAV" export-offline --cache "$work/lcache" --out "$work/oexport" --quiet >/dev/null 2>&1 ||
  bad "export-offline (oracle rows)"
/usr/bin/python3 - "$work/lcache" "$work/lexport" "$work/oexport" <<'PY' && ok || bad "export-offline learned rows"
import json, os, sys
import h5py, numpy as np
cache, learned, oracle = sys.argv[1:]
scenes = json.load(open(os.path.join(learned, "scenes.json")))
pairs = scenes.items() if isinstance(scenes, dict) else [(s["scene_id"], s["folder"]) for s in scenes]
checked = 0
for scene_id, folder in pairs:
    with h5py.File(os.path.join(cache, scene_id, "learned.h5")) as l:
        present = l["present"][()].astype(bool)
        conf, box, emb = l["confidence"][()][present], l["box"][()][present], l["appearance"][()][present]
    with h5py.File(os.path.join(learned, folder, "detr_features_22cls.hdf5")) as f:
        rows = np.concatenate([f[k][()] for k in f.keys()])
    with h5py.File(os.path.join(oracle, folder, "detr_features_22cls.hdf5")) as g:
        assert all(np.all(g[k][()][:, :256] == 0) for k in g.keys()), "oracle rows with features"
    # The same rows as learned.h5's present ones, whatever the state order.
    assert len(rows) == len(conf), (folder, len(rows), len(conf))
    assert np.allclose(np.sort(rows[:, 256]), np.sort(conf)), folder
    assert np.allclose(np.sort(rows[:, :16].sum(1)), np.sort(emb.sum(1)), atol=1e-4), folder
    assert np.allclose(np.sort(rows[:, 260:264].sum(1)), np.sort(box.sum(1)), atol=1e-3), folder
    assert np.all(rows[:, 16:256] == 0) and np.abs(rows[:, :16]).sum() > 0, folder
    checked += 1
assert checked == 2, checked
PY
"$DATNAV" cache --scenes "$lib" --out "$work/ocache" --size 96 --quiet >/dev/null 2>&1 || bad "cache (oracle)"
expect_fail "export-offline learned from an oracle cache" "holds no learned detector" \
  "$DATNAV" export-offline --cache "$work/ocache" --out "$work/x" --detector "learned:$work/det/detector.pt" --quiet

# The shipped detector on its default path (oneDNN, conv_stack.h) and on
# LibTorch's forward: the same scores on 300-px renders of a bathroom furnished
# with Sweet Home 3D models (every column but the time); DATNAV_CONV=bad is
# refused naming the variable.
"$DATNAV" gen-scenes --out "$work/shlib" --types bathroom --floorplans 24 --seed 0 --quiet \
  >/dev/null || bad "gen-scenes (Sweet Home 3D pack)"
scores() { grep "^| learned" "$1" | cut -d'|' -f2-7; }
for conv in torch winograd; do
  DATNAV_CONV=$conv "$DATNAV" eval-detector --scenes "$work/shlib" --split test --frames 60 \
    --detector "learned:$MODELS/detector-cpu.pt" >"$work/conv-$conv.out" 2>"$work/conv-$conv.err" ||
    { bad "eval-detector DATNAV_CONV=$conv"; cat "$work/conv-$conv.err"; }
done
if [ -n "$(scores "$work/conv-torch.out")" ] &&
   [ "$(scores "$work/conv-torch.out")" = "$(scores "$work/conv-winograd.out")" ]; then ok; else
  bad "the oneDNN detector scores differ from LibTorch's"; cat "$work/conv-torch.out" "$work/conv-winograd.out"; fi
expect_fail "DATNAV_CONV=bad" "DATNAV_CONV=bad is not a convolution path: expected torch, direct or winograd" \
  env DATNAV_CONV=bad "$DATNAV" eval-detector --scenes "$work/shlib" --split test --frames 4 \
  --detector "learned:$MODELS/detector-cpu.pt"

# The shipped DAT checkpoint was trained with the shipped learned detector:
# refused under another detector, run with its own when --detector is not given.
expect_fail "checkpoint under another detector" "was trained with --detector learned but the run uses noisy" \
  "$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent "dat:$MODELS/dat-cpu.pt" --detector noisy \
  --quiet --out "$work/refused.jsonl"
"$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent "dat:$MODELS/dat-cpu.pt" --seed 1 --quiet \
  --detector learned --out "$work/explicit.jsonl" 2>/dev/null || bad "eval dat --detector learned"
cp "$MODELS/detector-cpu.pt" "$work/copy-of-shipped.pt"
"$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent "dat:$MODELS/dat-cpu.pt" --seed 1 --quiet \
  --detector "learned:$work/copy-of-shipped.pt" --out "$work/copy.jsonl" 2>/dev/null || bad "eval dat with a copy"
# Argmax by default; --sample samples (other records, another run id).
"$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent "dat:$MODELS/dat-cpu.pt" --seed 1 --quiet \
  --out "$work/argmax.jsonl" 2>/dev/null || bad "eval dat argmax"
"$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent "dat:$MODELS/dat-cpu.pt" --seed 1 --quiet \
  --out "$work/argmax2.jsonl" --workers 2 2>/dev/null || bad "eval dat argmax (2 workers)"
"$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent "dat:$MODELS/dat-cpu.pt" --seed 1 --quiet \
  --sample --out "$work/sample.jsonl" 2>/dev/null || bad "eval dat --sample"
cmp -s <(sort "$work/argmax.jsonl") <(sort "$work/argmax2.jsonl") && ok || bad "argmax records differ between 1 and 2 workers"
# Without --detector eval followed the checkpoint's: the records of --detector
# learned, and of a copy of the file elsewhere (same run id: no path in it).
cmp -s <(sort "$work/argmax.jsonl") <(sort "$work/explicit.jsonl") && ok || bad "eval without --detector did not follow the checkpoint's"
cmp -s <(sort "$work/argmax.jsonl") <(sort "$work/copy.jsonl") && ok || bad "a copy of the shipped detector gave other records"
[ "$(actions "$work/argmax.jsonl")" != "$(actions "$work/sample.jsonl")" ] && ok || bad "--sample changed no action"
run_of() { /usr/bin/python3 -c "import json,sys; print(json.loads(open(sys.argv[1]).readline())['run'])" "$1"; }
[ "$(run_of "$work/argmax.jsonl")" != "$(run_of "$work/sample.jsonl")" ] && ok || bad "--sample has the argmax run id"
# An argmax episode repeats its action after the same observation history: at
# the state of every step it takes exactly what the model's greedy policy
# gives; checked by running the same episode file twice with different seeds.
"$DATNAV" eval --scenes "$lib" --episodes "$eps" --agent "dat:$MODELS/dat-cpu.pt" --seed 9 --quiet \
  --out "$work/argmax9.jsonl" 2>/dev/null || bad "eval dat argmax seed 9"
[ "$(actions "$work/argmax.jsonl")" = "$(actions "$work/argmax9.jsonl")" ] && ok || bad "argmax actions depend on the seed"
finish detector_cli
