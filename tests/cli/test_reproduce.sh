#!/usr/bin/env bash
# `datnav reproduce` end to end on a tiny budget: 2 rows (Baseline, DAT) x 2
# seeds on 4 primitive bathrooms. Checks every stage's files, that the chosen
# checkpoint and its val SR are the run's best.txt, that the table equals
# `datnav table` on the same records, that a rerun skips everything, and that a
# run killed (kill -9 of its process group) in the middle and rerun gives the
# same records and table as the uninterrupted one.
set -u
: "${DATNAV:?path of the datnav binary}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export LP_NUM_THREADS=1
failed=0
bad() { failed=$((failed + 1)); echo "FAIL: $*"; }
PY=/usr/bin/python3

args=(--table sota --rows Baseline,DAT --seeds 2 --types bathroom --floorplans 1,2,21,22
      --pack builtin --per-type 6 --size 64 --imitation-updates 6 --updates 4 --envs 4
      --rollout 6 --val-every 2 --jobs 2)

# The library is made once and shared, so the runs below differ only in what they train.
"$DATNAV" gen-scenes --out "$work/lib" --types bathroom --floorplans 1,2,21,22 --pack builtin \
  --seed 0 --quiet >/dev/null || { echo "FAIL: gen-scenes"; exit 1; }

"$DATNAV" reproduce "${args[@]}" --scenes "$work/lib" --out "$work/a" >"$work/a.out" 2>"$work/a.err" \
  || { tail -20 "$work/a.err"; echo "FAIL: reproduce"; exit 1; }
for f in val.json.gz test.json.gz table.md table.tex table.csv manifest.json stages/cache.done \
         runs/ablation-1-seed1/best.pt runs/dat-seed2/best.pt runs/dat-seed2/train.done \
         results/ablation-1-seed1.jsonl results/dat-seed2.jsonl; do
  [ -s "$work/a/$f" ] || bad "reproduce did not write $f"
done
[ -d "$work/a/cache/bathroom_01" ] || bad "no cache of bathroom_01"
grep -q "Baseline" "$work/a.out" || bad "the table is not printed"

# The table is `datnav table` on the same records.
for fmt in md csv; do
  "$DATNAV" table --kind sota --format $fmt \
    --run "Baseline=$work/a/results/ablation-1-seed1.jsonl,$work/a/results/ablation-1-seed2.jsonl" \
    --run "DAT=$work/a/results/dat-seed1.jsonl,$work/a/results/dat-seed2.jsonl" >"$work/by_hand.$fmt" \
    || bad "datnav table $fmt"
  cmp -s "$work/by_hand.$fmt" "$work/a/table.$fmt" || bad "table.$fmt differs from datnav table"
done

# sight.md: the learned rows, DAT minus the baseline (datnav table --kind sight).
"$DATNAV" table --kind sight \
  --run "Baseline=$work/a/results/ablation-1-seed1.jsonl,$work/a/results/ablation-1-seed2.jsonl" \
  --run "DAT=$work/a/results/dat-seed1.jsonl,$work/a/results/dat-seed2.jsonl" >"$work/sight.md" \
  || bad "datnav table --kind sight"
cmp -s "$work/sight.md" "$work/a/sight.md" && grep -q "| DAT − Baseline |" "$work/a/sight.md" ||
  bad "sight.md differs from datnav table --kind sight"

# The manifest: every stage with its command, the checkpoint chosen on val
# and its SR equal to the run's best.txt, the eval seed following the training seed.
$PY - "$work/a" <<'PY' || bad "manifest content"
import json, os, sys
d = sys.argv[1]
m = json.load(open(os.path.join(d, "manifest.json")))
st = m["stages"]
assert m["table"] == "sota" and m["seeds"] == 2, m
names = {"val episodes", "test episodes", "cache", "train Baseline seed 1", "train DAT seed 2",
         "test Baseline seed 1", "test DAT seed 2", "table md", "table latex", "table csv"}
assert names <= set(st), set(st)
for s in st.values():
    assert s["command"].startswith("datnav "), s
for run, name in (("ablation-1-seed1", "train Baseline seed 1"), ("dat-seed2", "train DAT seed 2")):
    sr, update = open(os.path.join(d, "runs", run, "best.txt")).read().split()
    assert abs(st[name]["val_sr"] - 100 * float(sr)) < 1e-6, (st[name], sr)
    assert st[name]["checkpoint_update"] == int(update)
    assert st[name]["checkpoint"].endswith(run + "/best.pt")
assert "--seed 1002" in st["test DAT seed 2"]["command"], st["test DAT seed 2"]
assert "best.pt" in st["test DAT seed 2"]["command"]
# The baseline has no Pretrain: no imitation updates were passed to it.
assert "--imitation-updates" not in st["train Baseline seed 1"]["command"]
assert "--imitation-updates 6" in st["train DAT seed 1"]["command"]
PY

# A rerun does nothing but the tables.
"$DATNAV" reproduce "${args[@]}" --scenes "$work/lib" --out "$work/a" >/dev/null 2>"$work/again.err" \
  || bad "rerun failed"
[ "$(grep -c 'done before' "$work/again.err")" -ge 10 ] || bad "a rerun redid finished stages"

# Another table kind into the same folder is refused.
if "$DATNAV" reproduce --table ablation --scenes "$work/lib" --out "$work/a" --dry-run >/dev/null 2>&1; then
  : # a dry run writes nothing
fi
if "$DATNAV" reproduce --table ablation --rows ablation-1 --seeds 2 --types bathroom \
     --floorplans 1,2,21,22 --pack builtin --per-type 6 --size 64 --scenes "$work/lib" \
     --out "$work/a" >/dev/null 2>"$work/other.err"; then
  bad "a folder of another table was reused"
fi
grep -q "manifest.json" "$work/other.err" || bad "refusal does not name the manifest"

# Killed in the middle (the whole process group, as a batch system does), then rerun.
setsid "$DATNAV" reproduce "${args[@]}" --scenes "$work/lib" --out "$work/b" >/dev/null 2>"$work/b.err" &
pid=$!
for _ in $(seq 1 600); do
  [ -e "$work/b/runs/ablation-1-seed2/log.csv" ] && break
  sleep 0.1
done
kill -9 -- -"$pid" 2>/dev/null
wait "$pid" 2>/dev/null
[ -e "$work/b/results/dat-seed2.jsonl" ] && bad "the kill came too late to test anything"
"$DATNAV" reproduce "${args[@]}" --scenes "$work/lib" --out "$work/b" >/dev/null 2>"$work/b2.err" \
  || { tail -5 "$work/b2.err"; bad "rerun after kill failed"; }
# Records name their agent by checkpoint path (and hash it into the run id):
# compared with that field and the run id left out.
$PY "$(dirname "$0")/same_records.py" "$work/a" "$work/b" 6 ablation-1-seed1 ablation-1-seed2 \
  dat-seed1 dat-seed2 || bad "records after a kill and rerun differ from the uninterrupted run"
for f in table.md table.csv; do
  cmp -s "$work/a/$f" "$work/b/$f" || bad "$f after a kill and rerun differs from the uninterrupted run"
done

# The RoboTHOR table: apartments 1-89 (60 train, 15 val, 14 test) by default,
# Random / Baseline / DAT, the robothor table layout; --types still wins.
"$DATNAV" reproduce --table robothor --out "$work/r" --dry-run >"$work/r.plan" 2>&1 \
  || bad "reproduce --table robothor --dry-run failed"
grep -q "gen-scenes --out $work/r/scenes --types apartment --floorplans 1-89 " "$work/r.plan" \
  || bad "the robothor plan does not generate apartments 1-89"
grep -q "table --kind robothor" "$work/r.plan" || bad "the robothor plan has no robothor table"
grep -q "train .*--variant ablation-1 .*--episode-steps 100" "$work/r.plan" || bad "the robothor plan has no baseline with 100-step episodes"
"$DATNAV" reproduce --table robothor --types bathroom --floorplans 1,2 --out "$work/r2" --dry-run \
  >"$work/r2.plan" 2>&1 || bad "reproduce --table robothor --types bathroom --dry-run failed"
grep -q -- "--types bathroom --floorplans 1,2 " "$work/r2.plan" || bad "--types did not win"
[ -e "$work/r" ] && bad "a dry run wrote $work/r"
# The robothor table sees through the apartments' shipped detector by default.
grep -q -- "--detector learned:builtin:detector-robothor-cpu" "$work/r.plan" ||
  bad "the robothor plan does not use the apartments' shipped detector"
# --add-rows: a variant beside the table's rows, trained and tested like them.
"$DATNAV" reproduce --table sota --out "$work/s" --add-rows dat-spatial --dry-run >"$work/s.plan" 2>&1 \
  || bad "reproduce --add-rows dat-spatial --dry-run failed"
grep -q "train .*--variant dat-spatial --seed 3 " "$work/s.plan" && grep -q -- "--run 'DAT (spatial)=" "$work/s.plan" \
  && grep -q -- "--detector learned " "$work/s.plan" || bad "the --add-rows plan"
"$DATNAV" reproduce --table sota --out "$work/s" --add-rows dat --dry-run >/dev/null 2>"$work/s.err" &&
  bad "--add-rows of a row the table has was accepted"
grep -q "dat is a row already" "$work/s.err" || bad "--add-rows dat: $(cat "$work/s.err")"

if [ "$failed" -ne 0 ]; then
  echo "$failed check(s) failed"
  exit 1
fi
echo "reproduce end to end: all checks passed"
