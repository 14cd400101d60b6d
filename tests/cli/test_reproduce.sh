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
src=$(cd "$(dirname "$0")/../.." && pwd)  # the repository (tools/memory-speed.sh)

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
# The longest chains (DAT: imitation + RL) start before the baseline's (RL only).
first=$(grep -m1 -o "train [A-Za-z]* seed [0-9]*: datnav train" "$work/a.err")
[ "$first" = "train DAT seed 1: datnav train" ] || bad "the longest chains do not start first: $first"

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
# CPU time per stage (the command and its children, user + system) and per invocation.
for name in ("train Baseline seed 1", "train DAT seed 2", "cache"):
    assert 0 < st[name]["cpu_s"], st[name]
assert 0 < m["last_invocation_cpu_s"], m
PY
grep -q "^CPU: .* core-hours in .* cores busy on average, --parallel 2" "$work/a.err" \
  || bad "reproduce does not report its CPU use: $(tail -3 "$work/a.err")"

# A rerun does nothing but the tables, and keeps the CPU figures of the run that did the work.
cpu_before=$($PY -c "import json,sys; print(json.load(open(sys.argv[1]))['last_invocation_cpu_s'])" "$work/a/manifest.json")
"$DATNAV" reproduce "${args[@]}" --scenes "$work/lib" --out "$work/a" >/dev/null 2>"$work/again.err" \
  || bad "rerun failed"
[ "$(grep -c 'done before' "$work/again.err")" -ge 10 ] || bad "a rerun redid finished stages"
cpu_after=$($PY -c "import json,sys; print(json.load(open(sys.argv[1]))['last_invocation_cpu_s'])" "$work/a/manifest.json")
[ "$cpu_before" = "$cpu_after" ] || bad "a rerun of the tables alone replaced last_invocation_cpu_s ($cpu_before -> $cpu_after)"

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

# Committed records (--results): a finished folder writes its runs into the
# records folder; a fresh folder then takes every run from there (no
# training, no cache) and gives the same table; a run whose configuration
# changed runs again and replaces its records.
"$DATNAV" reproduce "${args[@]}" --scenes "$work/lib" --out "$work/a" --results "$work/res" \
  >/dev/null 2>"$work/pub.err" || { tail -5 "$work/pub.err"; bad "reproduce --results failed"; }
for n in ablation-1-seed1 ablation-1-seed2 dat-seed1 dat-seed2; do
  for f in "$n.jsonl.gz" "$n.key.json" "runs/$n/log.csv" "runs/$n/best.txt" "runs/$n/config.txt"; do
    [ -s "$work/res/$f" ] || bad "--results did not write $f"
  done
  cmp -s <(gzip -dc "$work/res/$n.jsonl.gz") "$work/a/results/$n.jsonl" || bad "$n: committed records differ"
done
[ -e "$work/res/runs/dat-seed1/best.pt" ] && bad "a checkpoint was committed"
# The kernels each run trained with travel with it (one line per session).
grep -qx "from update 0: LibTorch .*; BLAS: .*" "$work/res/runs/dat-seed1/machine.txt" \
  && [ "$(wc -l <"$work/res/runs/dat-seed1/machine.txt")" -eq 1 ] \
  || bad "runs/dat-seed1/machine.txt: $(cat "$work/res/runs/dat-seed1/machine.txt" 2>&1)"
cmp -s "$work/res/test.json.gz" "$work/a/test.json.gz" || bad "the test episodes were not committed"
grep -q '"test Baseline seed 1"' "$work/res/manifest.json" || bad "the committed manifest lacks the runs"
"$DATNAV" reproduce "${args[@]}" --scenes "$work/lib" --out "$work/c" --results "$work/res" \
  >/dev/null 2>"$work/c.err" || { tail -5 "$work/c.err"; bad "reproduce from committed records failed"; }
[ "$(grep -c 'taken from' "$work/c.err")" -eq 4 ] || bad "not every run was taken: $(cat "$work/c.err")"
grep -q "datnav train" "$work/c.err" && bad "a committed run was trained again"
grep -q "cache: not needed" "$work/c.err" && [ ! -e "$work/c/cache" ] || bad "the cache was made for nothing"
for f in table.md table.csv sight.md; do
  cmp -s "$work/a/$f" "$work/c/$f" || bad "$f from committed records differs"
done
$PY - "$work/c/manifest.json" <<'PY' || bad "imported stages are not recorded with their wall time"
import json, sys
st = json.load(open(sys.argv[1]))["stages"]
for name in ("train DAT seed 1", "test Baseline seed 2"):
    assert st[name]["imported_from"].endswith("res"), st[name]
    assert st[name]["wall_s"] > 0, st[name]
PY
# datnav table --results: the same cells; the table's other rows marked missing.
"$DATNAV" table --kind sota --results "$work/res" --seeds 2 >"$work/res.md" || bad "table --results"
for row in Baseline DAT; do
  [ "$(grep "^| $row |" "$work/res.md")" = "$(grep "^| $row |" "$work/a/table.md")" ] \
    || bad "table --results: row $row differs"
done
grep -q "^| DOA | — |" "$work/res.md" && grep -q "partial table, seeds so far: Random 0 of 2, DOA 0 of 2" \
  "$work/res.md" || bad "table --results does not mark the missing rows: $(cat "$work/res.md")"
# A second folder fills in what the first lacks (the first holding a seed wins).
mkdir -p "$work/res2"
cp "$work/res/dat-seed1.jsonl.gz" "$work/res2/random-seed1.jsonl.gz"
"$DATNAV" table --kind sota --results "$work/res2" --results "$work/res" --seeds 2 >"$work/res12.md" \
  || bad "table --results twice"
[ "$(grep "^| DAT |" "$work/res12.md")" = "$(grep "^| DAT |" "$work/a/table.md")" ] &&
  grep -q "seeds so far: Random 1 of 2, DOA 0 of 2" "$work/res12.md" || bad "table --results twice: $(cat "$work/res12.md")"
"$DATNAV" table --kind sota --results "$work/nowhere" >/dev/null 2>"$work/nw.err" && bad "table --results of no folder"
grep -q "nowhere: no such folder" "$work/nw.err" || bad "table --results of no folder: $(cat "$work/nw.err")"
# A changed configuration (the baseline with 5 updates) runs again and replaces its records.
changed=("${args[@]}")
for k in "${!changed[@]}"; do
  [ "${changed[$k]}" = "--updates" ] && changed[$((k + 1))]=5
  [ "${changed[$k]}" = "--rows" ] && changed[$((k + 1))]=Baseline
done
"$DATNAV" reproduce "${changed[@]}" --scenes "$work/lib" --out "$work/d" --results "$work/res" \
  >/dev/null 2>"$work/d.err" || { tail -5 "$work/d.err"; bad "reproduce of a changed configuration failed"; }
grep -q "ablation-1-seed1: .*res holds it under another configuration (train: committed" "$work/d.err" \
  || bad "the changed run is not reported: $(head -5 "$work/d.err")"
grep -q "train Baseline seed 2: datnav train" "$work/d.err" || bad "the changed run was not trained"
grep -q -- "--updates 5" "$work/res/ablation-1-seed1.key.json" || bad "the rerun did not replace the key"
grep -q -- "--updates 4" "$work/res/dat-seed1.key.json" || bad "a run outside the plan was touched"

# Killed in the middle (the whole process group, as a batch system does), then rerun.
setsid "$DATNAV" reproduce "${args[@]}" --scenes "$work/lib" --out "$work/b" >/dev/null 2>"$work/b.err" &
pid=$!
for _ in $(seq 1 600); do
  [ -e "$work/b/runs/dat-seed2/log.csv" ] && break
  sleep 0.1
done
kill -9 -- -"$pid" 2>/dev/null
wait "$pid" 2>/dev/null
[ -e "$work/b/results/ablation-1-seed2.jsonl" ] && bad "the kill came too late to test anything"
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

# The memory table on a tiny budget, end to end: two of its rows (the TOMG and
# object features at L = 10), one seed, the table with each run's memory and
# throughput (from its runs/RUN/ record), and the figure.
mem=(--table memory --rows memory-tomg-10,memory-object-10 --seeds 1 --types bathroom
     --floorplans 1,2,21,22 --pack builtin --per-type 6 --size 64 --imitation-updates 6
     --updates 4 --envs 4 --rollout 6 --val-every 2 --jobs 2)
"$DATNAV" reproduce "${mem[@]}" --scenes "$work/lib" --out "$work/m" >/dev/null 2>"$work/m.err" \
  || { tail -5 "$work/m.err"; bad "reproduce --table memory failed"; }
grep -q "^| TOMG 10 nodes |" "$work/m/table.md" && grep -q "^| Object 10 nodes |" "$work/m/table.md" \
  || bad "the memory table's rows: $(cat "$work/m/table.md" 2>&1)"
grep -q "memory_feature=object" "$work/m/runs/memory-object-10-seed1/config.txt" \
  || bad "the object row did not train an object memory"
# By hand: the TOMG 10 nodes x 9 floats = 360 B = 0.35 KiB; object features
# 10 x (4 + 22 rows x 22 values) x 4 B = 19520 B = 19.06 KiB; then steps/s.
grep -q "^| TOMG 10 nodes | .* | 0.35 | [1-9][0-9]* |$" "$work/m/table.md" \
  || bad "the TOMG row's memory and steps/s: $(grep TOMG "$work/m/table.md")"
grep -q "^| Object 10 nodes | .* | 19.06 | [1-9][0-9]* |$" "$work/m/table.md" \
  || bad "the object row's memory and steps/s: $(grep Object "$work/m/table.md")"
"$DATNAV" table --kind memory --run "TOMG 10 nodes=$work/m/results/memory-tomg-10-seed1.jsonl" \
  >"$work/m/again.md" || bad "datnav table --kind memory --run"
grep -q "| 0.35 |" "$work/m/again.md" || bad "table --run does not find the run's record"
"$DATNAV" plot memory "$work/m/table.csv" --out "$work/m/memory.png" >/dev/null 2>"$work/m.plot" \
  && [ -s "$work/m/memory.png" ] || bad "plot memory: $(cat "$work/m.plot")"
"$DATNAV" plot memory "$work/m/table.md" --out "$work/m/bad.png" >/dev/null 2>"$work/m.bad" \
  && bad "plot memory took a Markdown table"
grep -q "not a memory table" "$work/m.bad" || bad "plot memory's refusal: $(cat "$work/m.bad")"
# The figure's speed panel measured one row at a time on the run's own cache
# (tools/memory-speed.sh): updates 1..3 of 64 envs x 32 steps are 4096 env
# steps by hand, and the plotted steps/s are the script's, per feature.
det=$(grep -o -m1 -- '--detector [^ "]*' "$work/m/manifest.json" | head -1 | cut -d' ' -f2)
[ -n "$det" ] || bad "no --detector in the memory run's manifest"
SIZE=64 UPDATES=3 FROM=1 LENGTHS=10 FEATURES="tomg object" \
  bash "$src/tools/memory-speed.sh" "$DATNAV" "$work/lib" "$work/m/cache" "$work/m/speed.csv" "$det" \
  >/dev/null 2>"$work/m.speed" || bad "memory-speed.sh: $(tail -3 "$work/m.speed")"
[ "$(head -1 "$work/m/speed.csv")" = "feature,L,variant,from,updates,env_steps,seconds,steps_per_s" ] \
  && grep -q "^tomg,10,memory-tomg-10,1,3,4096,[0-9.]*,[0-9.]*$" "$work/m/speed.csv" \
  && grep -q "^object,10,memory-object-10,1,3,4096,[0-9.]*,[0-9.]*$" "$work/m/speed.csv" \
  || bad "memory-speed.sh's CSV: $(cat "$work/m/speed.csv" 2>&1)"
# Any variant's speed the same way (tools/train-speed.sh), with the OpenBLAS
# kernels that ran named as `datnav version --torch` names them.
kernels=$("$DATNAV" version --torch | sed -n 's/^BLAS: OpenBLAS.* \([A-Za-z0-9]*\) MAX_THREADS.*/\1/p')
SIZE=64 UPDATES=3 FROM=1 VARIANTS="ablation-1 tamsa-tcn" \
  bash "$src/tools/train-speed.sh" "$DATNAV" "$work/lib" "$work/m/cache" "$work/m/rows.csv" "$det" \
  >/dev/null 2>"$work/m.rows" || bad "train-speed.sh: $(tail -3 "$work/m.rows")"
[ "$(head -1 "$work/m/rows.csv")" = "variant,blas_kernels,from,updates,env_steps,seconds,steps_per_s" ] \
  && grep -q "^ablation-1,${kernels:-unknown},1,3,4096,[0-9.]*,[0-9.]*$" "$work/m/rows.csv" \
  && grep -q "^tamsa-tcn,${kernels:-unknown},1,3,4096,[0-9.]*,[0-9.]*$" "$work/m/rows.csv" \
  && [ "$(wc -l <"$work/m/rows.csv")" -eq 3 ] \
  || bad "train-speed.sh's CSV: $(cat "$work/m/rows.csv" 2>&1)"
UPDATES=3 FROM=3 bash "$src/tools/train-speed.sh" "$DATNAV" "$work/lib" "$work/m/cache" \
  "$work/m/no.csv" >/dev/null 2>"$work/m.norows" && bad "train-speed.sh took FROM = UPDATES"
grep -q "need 1 <= FROM < UPDATES" "$work/m.norows" && [ ! -e "$work/m/no.csv" ] \
  || bad "train-speed.sh's refusal: $(cat "$work/m.norows")"
VARIANTS="ablation-1 no-such-row" SIZE=64 UPDATES=3 FROM=1 bash "$src/tools/train-speed.sh" \
  "$DATNAV" "$work/lib" "$work/m/cache" "$work/m/half.csv" "$det" >/dev/null 2>"$work/m.half" \
  && bad "train-speed.sh took an unknown variant"
grep -q "unknown DAT variant 'no-such-row'" "$work/m.half" && [ ! -e "$work/m/half.csv" ] \
  || bad "train-speed.sh after a failed row: $(tail -2 "$work/m.half"); $(ls "$work/m")"
"$DATNAV" plot memory "$work/m/table.csv" --speed "$work/m/speed.csv" --out "$work/m/speed.png" \
  --print >"$work/m.speed.print" 2>&1 && [ -s "$work/m/speed.png" ] \
  || bad "plot memory --speed: $(tail -3 "$work/m.speed.print")"
for f in tomg:TOMG object:Object; do
  rate=$(grep "^${f%%:*},10," "$work/m/speed.csv" | cut -d, -f8)
  grep -q "^Train steps/s	${f#*:}	L=10	$(printf %.4f "$rate")	" "$work/m.speed.print" \
    || bad "plot memory --speed did not plot ${f#*:}'s $rate steps/s: $(grep steps "$work/m.speed.print")"
done
printf 'feature,L,steps\ntomg,10,5\n' >"$work/m/bad-speed.csv"
"$DATNAV" plot memory "$work/m/table.csv" --speed "$work/m/bad-speed.csv" --out "$work/m/b.png" \
  >/dev/null 2>"$work/m.bad" && bad "plot memory --speed took a file of other columns"
grep -q "bad-speed.csv: not a speed table" "$work/m.bad" || bad "--speed's refusal: $(cat "$work/m.bad")"

if [ "$failed" -ne 0 ]; then
  echo "$failed check(s) failed"
  exit 1
fi
echo "reproduce end to end: all checks passed"
