#!/bin/bash
# The memory figure's training speed, measured under control: for every stored
# feature (TOMG, object, image) and L, a short `datnav train` on a state cache,
# one run at a time on one core, and its env steps per second over updates
# FROM..UPDATES (the first ones load the rooms' cache and are left out).
# `datnav table --kind memory` reports each training's own rate as it ran (two
# at a time, under whatever else ran); this script is the figure's speed panel
# on a quiet machine (datnav plot memory TABLE.csv --speed SPEED.csv).
#
# Usage: tools/memory-speed.sh DATNAV SCENES CACHE OUT.csv [DETECTOR]
#   DATNAV    the datnav binary
#   SCENES    the reproduction's scene library (OUT/scenes of reproduce)
#   CACHE     its state cache (OUT/cache), with the detector's rows
#   OUT.csv   written: feature,L,variant,from,updates,env_steps,seconds,steps_per_s
#   DETECTOR  the detector spec the cache holds (default learned:models/detector-cpu.pt)
# Environment: UPDATES (default 30), FROM (default 10), LENGTHS (default
# "10 20 27 40"), FEATURES (default "tomg object image"), SEED (default 1),
# SIZE (default 300: the image size the cache was built with, reproduce's).
# Nothing else should run meanwhile: the figures are only comparable within
# one run of this script on one machine.
set -euo pipefail
if [ $# -lt 4 ] || [ $# -gt 5 ]; then
  sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
datnav=$1 scenes=$2 cache=$3 out=$4 detector=${5:-learned:models/detector-cpu.pt}
updates=${UPDATES:-30} from=${FROM:-10} seed=${SEED:-1} size=${SIZE:-300}
lengths=${LENGTHS:-10 20 27 40} features=${FEATURES:-tomg object image}
[ -x "$datnav" ] || { echo "memory-speed: $datnav: not an executable" >&2; exit 2; }
[ -d "$scenes" ] || { echo "memory-speed: $scenes: no scene library there" >&2; exit 2; }
[ -d "$cache" ] || { echo "memory-speed: $cache: no state cache there" >&2; exit 2; }
if ! [ "$from" -ge 1 ] 2>/dev/null || ! [ "$updates" -gt "$from" ] 2>/dev/null; then
  echo "memory-speed: need 1 <= FROM < UPDATES (got FROM=$from UPDATES=$updates)" >&2
  exit 2
fi
work=$(mktemp -d)
tmp=$out.tmp
trap 'rm -rf "$work" "$tmp"' EXIT  # a failed run leaves no partial table
echo "feature,L,variant,from,updates,env_steps,seconds,steps_per_s" > "$tmp"
for feature in $features; do
  for l in $lengths; do
    variant=memory-$feature-$l
    echo "memory-speed: $variant ($updates updates)" >&2
    LP_NUM_THREADS=1 "$datnav" train --scenes "$scenes" --cache "$cache" --out "$work/$variant" \
      --preset cpu --variant "$variant" --seed "$seed" --envs 64 --rollout 32 \
      --updates "$updates" --imitation-updates 0 --val-per-type 0 --threads 1 \
      --size "$size" --detector "$detector" --log-every 1 --checkpoint-every 100000 --quiet
    rate=$(awk -F, -v from="$from" -v to="$updates" -v what="memory-speed: $variant" \
      -f "$(dirname "$0")/log-rate.awk" "$work/$variant/log.csv")
    echo "$feature,$l,$variant,$from,$updates,$rate" >> "$tmp"
    rm -rf "${work:?}/$variant"
  done
done
mv "$tmp" "$out"
cat "$out"
