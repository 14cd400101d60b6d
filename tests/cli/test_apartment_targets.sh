#!/usr/bin/env bash
# The target set end to end on apartments (issue 14): two builtin apartments
# (train floorplan 1, test floorplan 76) have RoboTHOR's 13-category set; their
# episodes ask only for those; `datnav train` makes a model of that set, which
# evaluates there; a model of the paper's 22 (models/dat-cpu.pt) is refused on
# them, and so is a training split that mixes the two sets; export-offline
# refuses an apartment's cache. Needs $DATNAV and $MODELS.
source "$(dirname "$0")/lib.sh"
: "${MODELS:?folder of the shipped checkpoints}"
PY=/usr/bin/python3

"$DATNAV" gen-scenes --out "$work/lib" --types apartment --floorplans 1,76 --pack builtin \
  --seed 0 --quiet >/dev/null || { echo "FAIL: gen-scenes"; exit 1; }
"$DATNAV" scene-info --json "$work/lib/apartment_76" >"$work/info.json" || bad "scene-info"
$PY - "$work/info.json" <<'PY' && ok || bad "scene-info does not give the robothor set"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["target_set"] == "robothor", j["target_set"]
robothor = {"AlarmClock", "Apple", "BaseballBat", "BasketBall", "Bowl", "GarbageCan", "HousePlant",
            "Laptop", "Mug", "RemoteControl", "SprayBottle", "Television", "Vase"}
targets = {c["category"] for c in j["categories"] if c["target"]}
assert targets and targets <= robothor, targets
assert not any(c["target"] for c in j["categories"] if c["category"] in ("Toaster", "Sink", "Chair"))
PY

"$DATNAV" gen-episodes --scenes "$work/lib" --split test --per-type 12 --seed 3 \
  --out "$work/test.json.gz" >/dev/null || bad "gen-episodes"
$PY - "$work/test.json.gz" <<'PY' && ok || bad "apartment episodes ask for categories outside robothor"
import gzip, json, sys
j = json.load(gzip.open(sys.argv[1]))
robothor = ["AlarmClock", "Apple", "BaseballBat", "BasketBall", "Bowl", "GarbageCan", "HousePlant",
            "Laptop", "Mug", "RemoteControl", "SprayBottle", "Television", "Vase"]
assert len(j["episodes"]) == 12
assert all(e["object_category"] in robothor for e in j["episodes"]), j["episodes"]
assert j["category_to_task_category_id"] == {c: i for i, c in enumerate(robothor)}
PY

# A model of the 22 categories is refused before any episode, in one message.
expect_fail "22-category model on apartments" \
  "was trained on the ai2thor target set but episode" \
  "$DATNAV" eval --scenes "$work/lib" --episodes "$work/test.json.gz" \
  --agent "dat:$MODELS/dat-cpu.pt" --out "$work/refused.jsonl" --size 300
[ -e "$work/refused.jsonl" ] && bad "a refused run wrote records"

# A short training on the apartment makes a robothor model that runs there.
"$DATNAV" train --scenes "$work/lib" --out "$work/run" --preset cpu --variant dat \
  --imitation-updates 4 --updates 2 --envs 4 --rollout 4 --size 64 --val-per-type 0 \
  --quiet >"$work/train.out" 2>&1 || { tail -5 "$work/train.out"; bad "train on apartments"; }
"$DATNAV" eval --scenes "$work/lib" --episodes "$work/test.json.gz" \
  --agent "dat:$work/run/checkpoint.pt" --out "$work/dat.jsonl" --size 64 --max-steps 20 \
  >/dev/null 2>"$work/eval.err" || { cat "$work/eval.err"; bad "eval of the apartment model"; }
[ "$(wc -l <"$work/dat.jsonl")" -eq 12 ] && ok || bad "the apartment model did not run 12 episodes"

# The shipped apartment model (models/dat-robothor-cpu.pt, docs/dat.md:
# trained under the paper's conditions, seeing through the apartments' learned
# detector) loads, follows the detector and image size it records (300 px), and finds
# targets in the unseen test apartment 76 (textured, as it was trained on)
# where random finds none (live, the eval seed of its reproduction).
"$DATNAV" gen-scenes --out "$work/lib76" --types apartment --floorplans 76 --pack auto \
  --seed 0 --quiet >/dev/null || bad "gen-scenes apartment 76"
"$DATNAV" gen-episodes --scenes "$work/lib76" --split test --per-type 24 --seed 3 \
  --out "$work/test76.json.gz" >/dev/null || bad "gen-episodes apartment 76"
"$DATNAV" eval --scenes "$work/lib76" --episodes "$work/test76.json.gz" \
  --agent "dat:$MODELS/dat-robothor-cpu.pt" --out "$work/shipped.jsonl" --seed 1001 \
  >/dev/null 2>"$work/shipped.err" || { cat "$work/shipped.err"; bad "eval of the shipped apartment model"; }
"$DATNAV" eval --scenes "$work/lib76" --episodes "$work/test76.json.gz" --agent random \
  --out "$work/random.jsonl" --seed 1001 --no-render >/dev/null 2>&1 || bad "random"
$PY - "$work/shipped.jsonl" "$work/random.jsonl" <<'PY' && ok || bad "the shipped apartment model does not beat random"
import json, sys
runs = [[json.loads(l) for l in open(f)] for f in sys.argv[1:]]
sr = [sum(r["success"] for r in run) for run in runs]
print("apartment_76: shipped DAT %d of 24, random %d of 24" % tuple(sr))
assert sr[0] > sr[1], sr
PY

# A train split mixing single rooms (ai2thor) and apartments (robothor).
"$DATNAV" gen-scenes --out "$work/lib" --types bathroom --floorplans 2 --pack builtin --seed 0 \
  --quiet >/dev/null || bad "gen-scenes bathroom"
expect_fail "mixed target sets" "the train split mixes target sets" \
  "$DATNAV" train --scenes "$work/lib" --out "$work/mixed" --imitation-updates 1 --updates 1 \
  --envs 4 --size 64 --val-per-type 0 --quiet

# export-offline writes the 22-target DAT format only.
rm -rf "$work/lib/bathroom_02"
"$DATNAV" cache --scenes "$work/lib" --out "$work/cache" --size 32 --image-size 0 --device cpu \
  --jobs 1 --quiet >/dev/null 2>&1 || bad "cache of the apartments"
$PY -c 'import json, sys; assert json.load(open(sys.argv[1]))["target_set"] == "robothor"' \
  "$work/cache/apartment_76/cache.json" && ok || bad "the apartment cache does not name its set"
expect_fail "export of an apartment cache" "export-offline writes the DAT code's AI2-THOR format" \
  "$DATNAV" export-offline --cache "$work/cache" --out "$work/offline"

finish "apartment targets"
