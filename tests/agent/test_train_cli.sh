#!/usr/bin/env bash
# End to end: `datnav train` on a small generated library lowers the imitation
# loss, writes its files, and the trained agent beats `random` on SR over the
# same test episodes; Ctrl-C saves a checkpoint and exits 130; a resume with
# other options is refused.
set -u
: "${DATNAV:?path of the datnav binary}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export LP_NUM_THREADS=1
failed=0
bad() { failed=$((failed + 1)); echo "FAIL: $*"; }
PY=/usr/bin/python3

"$DATNAV" gen-scenes --out "$work/lib" --types bathroom --floorplans 1-6,21,22 --quiet \
  >/dev/null || { echo "FAIL: gen-scenes"; exit 1; }
"$DATNAV" gen-episodes --scenes "$work/lib" --split test --per-type 60 --seed 11 \
  --out "$work/test.json.gz" >/dev/null || { echo "FAIL: gen-episodes"; exit 1; }

# A short run: imitation, then a few actor-critic updates, validation at the end.
# 800 imitation updates: after 400 the argmax policy had not always learned to
# call Done (one run of six in stop 39, with the features' last bits changed,
# gave SR 1.7 %; 800 updates gave 18-40 % in four runs, random 5 %).
"$DATNAV" train --scenes "$work/lib" --out "$work/run" --imitation-updates 800 --updates 8 \
  --envs 4 --size 64 --val-per-type 6 --val-every 0 --log-every 20 --seed 2 \
  2>"$work/train.err" || { cat "$work/train.err"; echo "FAIL: train"; exit 1; }
for f in checkpoint.pt best.pt log.csv train.txt config.txt val_episodes.json.gz; do
  [ -s "$work/run/$f" ] || bad "train did not write $f"
done
grep -q "validation SR" "$work/train.err" || bad "no validation SR in the progress lines"

# The log: imitation loss falls by a fifth from the first rows to the last
# imitation rows; actor-critic rows follow; the validation SR is in the last row.
$PY - "$work/run/log.csv" <<'PY' || bad "log.csv content"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
imit = [r for r in rows if r["phase"] == "imitation"]
ac = [r for r in rows if r["phase"] == "actor-critic"]
assert len(imit) == 40 and len(ac) >= 1, (len(imit), len(ac))
first = sum(float(r["loss"]) for r in imit[:3]) / 3
last = sum(float(r["loss"]) for r in imit[-3:]) / 3
print(f"imitation loss {first:.3f} -> {last:.3f}")
assert last < 0.8 * first, (first, last)
assert int(rows[-1]["update"]) == 808
assert float(rows[-1]["validation_sr"]) >= 0
PY

# Trained agent vs random on the same test episodes.
"$DATNAV" eval --scenes "$work/lib" --episodes "$work/test.json.gz" \
  --agent "dat:$work/run/checkpoint.pt" --out "$work/dat.jsonl" --size 64 --workers 2 --quiet \
  2>/dev/null || bad "eval dat"
"$DATNAV" eval --scenes "$work/lib" --episodes "$work/test.json.gz" --agent random \
  --out "$work/random.jsonl" --size 64 --workers 2 --quiet 2>/dev/null || bad "eval random"
$PY - "$work/dat.jsonl" "$work/random.jsonl" <<'PY' || bad "trained agent does not beat random"
import json, sys
def sr(path):
    rows = [json.loads(l) for l in open(path) if l.strip()]
    assert len(rows) == 60, len(rows)
    return 100.0 * sum(r["success"] for r in rows) / len(rows)
dat, rnd = sr(sys.argv[1]), sr(sys.argv[2])
print(f"SR trained {dat:.1f}% vs random {rnd:.1f}%")
assert dat >= rnd + 10, (dat, rnd)
PY

# Ctrl-C: the current update finishes, a checkpoint is written, exit 130.
"$DATNAV" train --scenes "$work/lib" --out "$work/stop" --imitation-updates 100000 --updates 0 \
  --envs 2 --size 32 --val-per-type 0 --quiet 2>"$work/stop.err" &
pid=$!
for _ in $(seq 1 100); do
  [ -s "$work/stop/log.csv" ] && [ "$(wc -l <"$work/stop/log.csv")" -ge 2 ] && break
  sleep 0.2
done
kill -INT $pid
wait $pid
rc=$?
[ $rc -eq 130 ] || bad "Ctrl-C: exit $rc, expected 130"
[ -s "$work/stop/checkpoint.pt" ] || bad "Ctrl-C: no checkpoint"
grep -q -- "--resume" "$work/stop.err" || bad "Ctrl-C: no hint to --resume"
# A resume with another seed is refused, naming the option.
"$DATNAV" train --scenes "$work/lib" --out "$work/stop" --imitation-updates 100000 --updates 0 \
  --envs 2 --size 32 --val-per-type 0 --quiet --resume --seed 9 2>"$work/err" && bad "resume with another seed ran"
grep -q "seed=9" "$work/err" || { bad "resume mismatch message"; cat "$work/err"; }
# A fresh run into a folder with a checkpoint is refused.
"$DATNAV" train --scenes "$work/lib" --out "$work/stop" --quiet 2>"$work/err" && bad "overwrite ran"
grep -q -- "--resume" "$work/err" || bad "overwrite message"
# A library without train-split scenes.
mkdir -p "$work/only_test" && cp -r "$work/lib/bathroom_22" "$work/only_test/"
"$DATNAV" train --scenes "$work/only_test" --out "$work/x" --quiet 2>"$work/err" && bad "no train scenes ran"
grep -q "train split" "$work/err" || bad "no-train-split message"

# The baseline (no Pretrain) refuses imitation updates unless --warm-start.
"$DATNAV" train --scenes "$work/lib" --out "$work/base" --variant ablation-1 \
  --imitation-updates 10 --quiet 2>"$work/err" && bad "baseline with imitation updates ran"
grep -q "has no Pretrain" "$work/err" || bad "baseline imitation message: $(cat "$work/err")"

# A full disk (a file-size limit; SIGXFSZ ignored, so writes fail with EFBIG)
# while saving the checkpoint: a clear error naming the file, exit 1 (not an
# abort), and no temporary file left behind.
(
  trap '' XFSZ
  ulimit -f 200
  exec "$DATNAV" train --scenes "$work/lib" --out "$work/full" --imitation-updates 4 --updates 0 \
    --envs 2 --size 32 --val-per-type 0 --checkpoint-every 2 --quiet
) 2>"$work/full.err"
rc=$?
[ $rc -eq 1 ] || bad "full disk: exit $rc, expected 1 ($(cat "$work/full.err"))"
grep -q "checkpoint.pt" "$work/full.err" || bad "full disk: message does not name the checkpoint: $(cat "$work/full.err")"
ls "$work/full"/*.tmp >/dev/null 2>&1 && bad "full disk: a .tmp file was left behind"

[ $failed -eq 0 ] && echo "train CLI: all checks passed"
exit $failed
