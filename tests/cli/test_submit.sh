#!/usr/bin/env bash
# datnav submit without a cluster: the scripts it writes are run here as
# Slurm would run them (each array task with its SLURM_ARRAY_TASK_ID, then the
# merge), and the merged metrics must equal a single-process run's, for eval
# on shared paths and with --node-local copies, and for cache. Bad
# invocations give one message and exit 1. test_submit_slurm.sh does the same
# through a real Slurm.
set -u
. "$(dirname "$0")/lib.sh"
small_library
E=(--scenes "$work/lib" --episodes "$work/e.json.gz" --agent random --seed 3 --no-render)
"$DATNAV" eval "${E[@]}" --out "$work/single.jsonl" --quiet 2>/dev/null || bad "single eval"
"$DATNAV" metrics "$work/single.jsonl" --json >"$work/single.json" || bad "single metrics"

# run_array DIR N: the array tasks, then the merge, as sbatch would run them.
run_array() {
  local dir=$1 n=$2 i
  for i in $(seq 0 $((n - 1))); do
    SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_JOB_ID=77 TMPDIR="$work/node" bash "$dir/array.sbatch" \
      >"$work/task.log" 2>&1 || { bad "task $i of $dir"; cat "$work/task.log"; }
  done
  bash "$dir/merge.sbatch" >"$work/merge.log" 2>&1 || { bad "merge of $dir"; cat "$work/merge.log"; }
}

for mode in shared node-local; do
  flags=()
  [ "$mode" = node-local ] && flags=(--node-local)
  mkdir -p "$work/node"
  "$DATNAV" submit eval --shards 3 --partition debug --time 0:10:00 "${flags[@]}" "${E[@]}" \
    --out "$work/$mode.jsonl" >"$work/out" 2>"$work/err" || { bad "$mode: submit"; cat "$work/err"; }
  s="$work/$mode.jsonl.slurm"
  grep -q "^#SBATCH --array=0-2$" "$s/array.sbatch" && grep -q "^#SBATCH --partition=debug$" "$s/array.sbatch" \
    && grep -q "^#SBATCH --time=0:10:00$" "$s/array.sbatch" && grep -q "afterok" "$s/submit.sh" \
    && grep -q "submit.sh" "$work/out" && ok || bad "$mode: scripts lack the array, partition, time or dependency"
  run_array "$s" 3
  [ "$(ls "$work"/"$mode".shard-*-of-3.jsonl | wc -l)" -eq 3 ] && ok || bad "$mode: not 3 shard files"
  cmp -s "$work/single.json" "$work/$mode.metrics.json" && ok \
    || { bad "$mode: merged metrics differ from one process"; diff "$work/single.json" "$work/$mode.metrics.json" | head; }
  grep -q "SR" "$work/$mode.metrics.txt" && ok || bad "$mode: no metrics table"
  if [ "$mode" = node-local ]; then
    grep -q 'cp -a' "$s/array.sbatch" && ok || bad "node-local: no copy in the task"
    [ -z "$(ls -A "$work/node")" ] && ok || bad "node-local: copies left on the node: $(ls "$work/node")"
  fi
done

# A task that is run again (a requeue) goes on where it stopped: same records.
before=$(md5sum <"$work/shared.shard-1-of-3.jsonl")
SLURM_ARRAY_TASK_ID=1 bash "$work/shared.jsonl.slurm/array.sbatch" >/dev/null 2>&1 || bad "rerun task"
[ "$(md5sum <"$work/shared.shard-1-of-3.jsonl")" = "$before" ] && ok || bad "a rerun task changed its shard"

# cache in 2 shards into one folder: the merge finds every scene complete.
"$DATNAV" submit cache --shards 2 --scenes "$work/lib" --out "$work/cache" --size 0 \
  >/dev/null 2>"$work/err" || { bad "submit cache"; cat "$work/err"; }
SLURM_ARRAY_TASK_ID=0 bash "$work/cache.slurm/array.sbatch" >"$work/c0.log" 2>&1 || bad "cache task 0"
[ "$(ls "$work/cache" | grep -c bathroom)" -eq 1 ] && ok || bad "cache task 0 did not cache exactly one scene: $(ls "$work/cache")"
SLURM_ARRAY_TASK_ID=1 bash "$work/cache.slurm/array.sbatch" >"$work/c1.log" 2>&1 || bad "cache task 1"
bash "$work/cache.slurm/merge.sbatch" >"$work/cm.log" 2>&1 || bad "cache merge"
grep -q "cached 0 scenes (2 already complete)" "$work/cm.log" && ok || { bad "cache merge did not find both scenes"; cat "$work/cm.log"; }

# Bad invocations.
expect_fail "no shards" "--shards" "$DATNAV" submit eval "${E[@]}" --out "$work/x.jsonl"
expect_fail "own shard" "--shard is set for each array task" "$DATNAV" submit eval --shards 2 "${E[@]}" \
  --shard 0/2 --out "$work/x.jsonl"
expect_fail "no out" "needs --out" "$DATNAV" submit eval --shards 2 "${E[@]}"
expect_fail "typo in the command" "--agnet" "$DATNAV" submit eval --shards 2 "${E[@]}" --agnet oracle \
  --out "$work/x.jsonl"
expect_fail "existing out" "already exists" "$DATNAV" submit eval --shards 2 "${E[@]}" --out "$work/single.jsonl"
[ ! -e "$work/x.jsonl.slurm" ] && ok || bad "a refused submit left scripts behind"
finish submit
