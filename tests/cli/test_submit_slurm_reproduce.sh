#!/usr/bin/env bash
# datnav submit reproduce through a real Slurm on this machine (slurm_lib.sh
# starts the daemons on localhost): `datnav submit reproduce --shards 2 --now`
# on a tiny budget submits the preparation job, the 2-task array that depends
# on it and the merge job that depends on the array; once the queue is empty
# the table and the records must equal a single `datnav reproduce` of the
# same arguments. Exits 77 (ctest: skipped) with the reason when the daemons
# are not installed or cannot start here (they need root).
set -u
. "$(dirname "$0")/lib.sh"
. "$(dirname "$0")/slurm_lib.sh"

"$DATNAV" gen-scenes --out "$work/lib" --types bathroom --floorplans 1,2,21,22 --pack builtin \
  --seed 0 --quiet >/dev/null || { echo "FAIL: gen-scenes"; exit 1; }
R=(--table sota --rows Baseline,DAT --seeds 1 --types bathroom --floorplans 1,2,21,22
   --pack builtin --per-type 4 --size 64 --imitation-updates 4 --updates 2 --envs 4
   --rollout 6 --val-every 2 --jobs 1 --parallel 1 --scenes "$work/lib")
"$DATNAV" reproduce "${R[@]}" --out "$work/single" >/dev/null 2>"$work/single.err" \
  || { tail -5 "$work/single.err"; bad "single reproduce"; }

"$DATNAV" submit reproduce --shards 2 --partition datnav --time 0:30:00 --now "${R[@]}" \
  --out "$work/cluster" >"$work/out" 2>"$work/err" || { bad "submit reproduce --now"; cat "$work/err"; }
cat "$work/out"
# Three submissions: the preparation, the array, the merge.
grep -q "submitted preparation job .*, array job .* (2 tasks) and merge job" "$work/out" && ok || bad "no job ids printed"
for _ in $(seq 400); do
  [ -z "$(squeue -h 2>/dev/null)" ] && [ -s "$work/cluster/table.md" ] && break
  sleep 1
done
[ -z "$(squeue -h 2>/dev/null)" ] && ok || { bad "jobs still queued after 400 s"; squeue; }
logs="$work/cluster.slurm/logs"
[ "$(ls "$logs" 2>/dev/null | wc -l)" -ge 4 ] && ok || { bad "not 4 job logs (prepare, 2 tasks, merge)"; ls -l "$logs"; }
for i in 0 1; do
  [ -s "$work/cluster/manifest.shard-$i-of-2.json" ] && ok || bad "array task $i wrote no shard manifest"
done
for f in table.md table.csv; do
  cmp -s "$work/single/$f" "$work/cluster/$f" && ok || {
    bad "$f differs from one process"
    diff "$work/single/$f" "$work/cluster/$f" | head
    tail -n 5 "$logs"/* 2>/dev/null
  }
done
/usr/bin/python3 "$(dirname "$0")/same_records.py" "$work/single" "$work/cluster" 4 \
  ablation-1-seed1 dat-seed1 && ok || bad "records differ from one process"
finish "submit reproduce through slurm"
