#!/usr/bin/env bash
# datnav submit reproduce without a cluster: the preparation job, the array
# tasks and the merge are run here as Slurm would run them, and the table and
# records must equal a single `datnav reproduce` of the same arguments. A
# shard before the preparation and bad invocations give one message, exit 1.
set -u
. "$(dirname "$0")/lib.sh"
PY=/usr/bin/python3
"$DATNAV" gen-scenes --out "$work/lib" --types bathroom --floorplans 1,2,21,22 --pack builtin \
  --seed 0 --quiet >/dev/null || { echo "FAIL: gen-scenes"; exit 1; }
R=(--table sota --rows Baseline,DAT --seeds 1 --types bathroom --floorplans 1,2,21,22
   --pack builtin --per-type 4 --size 64 --imitation-updates 4 --updates 2 --envs 4
   --rollout 6 --val-every 2 --jobs 1 --parallel 1 --scenes "$work/lib")

"$DATNAV" reproduce "${R[@]}" --out "$work/single" >/dev/null 2>"$work/single.err" \
  || { tail -5 "$work/single.err"; bad "single reproduce"; }

"$DATNAV" submit reproduce --shards 2 --time 0:30:00 "${R[@]}" --out "$work/cluster" \
  >"$work/out" 2>"$work/err" || { bad "submit reproduce"; cat "$work/err"; }
s="$work/cluster.slurm"
grep -q -- "--prepare-only$" "$s/prepare.sbatch" && grep -q "^#SBATCH --array=0-1$" "$s/array.sbatch" \
  && grep -q "^#SBATCH --time=0:30:00$" "$s/prepare.sbatch" \
  && [ "$(grep -c "afterok" "$s/submit.sh")" -eq 2 ] && grep -q -- '--shard "$i/2"' "$s/array.sbatch" \
  && ok || bad "scripts lack the preparation, the array or the two dependencies"

bash "$s/prepare.sbatch" >"$work/prepare.log" 2>&1 || { bad "preparation job"; tail -5 "$work/prepare.log"; }
[ -s "$work/cluster/stages/cache.done" ] && [ ! -e "$work/cluster/runs/dat-seed1/train.done" ] && ok \
  || bad "the preparation did not stop after the shared stages"
for i in 0 1; do
  SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_JOB_ID=5 bash "$s/array.sbatch" >"$work/task$i.log" 2>&1 \
    || { bad "array task $i"; tail -5 "$work/task$i.log"; }
  [ -s "$work/cluster/manifest.shard-$i-of-2.json" ] && ok || bad "task $i wrote no shard manifest"
done
# Task 0 trained the Baseline (row x seed 1), task 1 DAT (2); no tables yet.
[ -s "$work/cluster/runs/ablation-1-seed1/train.done" ] && [ -s "$work/cluster/runs/dat-seed1/train.done" ] \
  && [ ! -e "$work/cluster/table.md" ] && ok || bad "the shards did not train one chain each, or wrote tables"
bash "$s/merge.sbatch" >"$work/merge.log" 2>&1 || { bad "merge job"; tail -5 "$work/merge.log"; }
grep -q "Baseline" "$work/merge.log" && ok || bad "the merge log has no table"
for f in table.md table.csv; do
  cmp -s "$work/single/$f" "$work/cluster/$f" && ok || { bad "$f differs from one process"; diff "$work/single/$f" "$work/cluster/$f"; }
done
$PY "$(dirname "$0")/same_records.py" "$work/single" "$work/cluster" 4 ablation-1-seed1 dat-seed1 \
  && ok || bad "records differ from one process"
$PY - "$work/cluster" <<'PY' && ok || bad "the manifest lacks stage records"
import json, os, sys
b = sys.argv[1]
st = json.load(open(os.path.join(b, "manifest.json")))["stages"]
for name in ("cache", "train Baseline seed 1", "train DAT seed 1", "test DAT seed 1", "table md"):
    assert "wall_s" in st[name], (name, st.get(name))
assert st["train DAT seed 1"]["val_sr"] is not None
PY

# A shard before the preparation, and bad invocations.
expect_fail "shard before prepare" "run the same command with --prepare-only first" \
  "$DATNAV" reproduce "${R[@]}" --out "$work/fresh" --shard 0/2
# (an option clash is CLI11's usage error: its own exit code and help line)
"$DATNAV" reproduce "${R[@]}" --out "$work/fresh" --shard 0/2 --prepare-only >/dev/null 2>"$work/err" \
  && bad "--shard with --prepare-only was accepted" || { grep -q "excludes" "$work/err" && ok || bad "no clash message"; }
expect_fail "node-local" "--node-local is not possible" "$DATNAV" submit reproduce --shards 2 \
  --node-local "${R[@]}" --out "$work/x"
expect_fail "own prepare" "--prepare-only is set for each job" "$DATNAV" submit reproduce --shards 2 "${R[@]}" \
  --prepare-only --out "$work/x"
expect_fail "typo" "--seedz" "$DATNAV" submit reproduce --shards 2 "${R[@]}" --seedz 2 --out "$work/x"
[ ! -e "$work/x.slurm" ] && ok || bad "a refused submit left scripts behind"
finish "submit reproduce"
