#!/usr/bin/env bash
# datnav submit through a real Slurm on this machine (slurm_lib.sh starts the
# daemons on localhost): submits a 4-shard evaluation with `datnav submit eval
# --now`, waits for the merge job and compares its metrics with a
# single-process run's. Exits 77 (ctest: skipped) with the reason when the
# daemons are not installed or cannot start here (they need root).
set -u
. "$(dirname "$0")/lib.sh"
. "$(dirname "$0")/slurm_lib.sh"

small_library
E=(--scenes "$work/lib" --episodes "$work/e.json.gz" --agent random --seed 5 --no-render)
"$DATNAV" eval "${E[@]}" --out "$work/single.jsonl" --quiet 2>/dev/null || bad "single eval"
"$DATNAV" metrics "$work/single.jsonl" --json >"$work/single.json" || bad "single metrics"

"$DATNAV" submit eval --shards 4 --partition datnav --time 0:10:00 --now "${E[@]}" \
  --out "$work/cluster.jsonl" >"$work/out" 2>"$work/err" || { bad "submit --now"; cat "$work/err"; }
cat "$work/out"
grep -q "submitted array job" "$work/out" && ok || bad "no job ids printed"
for _ in $(seq 180); do
  [ -s "$work/cluster.metrics.json" ] && [ -z "$(squeue -h 2>/dev/null)" ] && break
  sleep 1
done
[ -z "$(squeue -h 2>/dev/null)" ] && ok || { bad "jobs still queued after 180 s"; squeue; }
[ "$(ls "$work"/cluster.shard-*-of-4.jsonl 2>/dev/null | wc -l)" -eq 4 ] && ok || bad "not 4 shard files"
cmp -s "$work/single.json" "$work/cluster.metrics.json" && ok || {
  bad "merged metrics differ from one process"
  diff "$work/single.json" "$work/cluster.metrics.json" | head
  tail -n 5 "$work/cluster.jsonl.slurm/logs/"*.log
}
finish submit-slurm
