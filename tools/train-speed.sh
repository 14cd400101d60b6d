#!/bin/bash
# Training speed of DAT variants, measured under control: for every variant, a
# short `datnav train` on a state cache, one run at a time on one core, and its
# env steps per second over updates FROM..UPDATES (the first updates read the
# rooms' caches and are left out). The same protocol as tools/memory-speed.sh
# (the memory figure's rows), for any rows: the baseline, the ablation, TAMSA
# and structure tables' variants by default.
#
# Usage: tools/train-speed.sh DATNAV SCENES CACHE OUT.csv [DETECTOR]
#   DATNAV    the datnav binary
#   SCENES    a reproduction's scene library (OUT/scenes of reproduce)
#   CACHE     its state cache (OUT/cache), with the detector's rows
#   OUT.csv   written: variant,blas_kernels,from,updates,env_steps,seconds,steps_per_s
#   DETECTOR  the detector spec the cache holds (default learned:models/detector-cpu.pt)
# Environment: VARIANTS (default: ablation-1 .. ablation-9, the TAMSA rows, the
# two separated structures), UPDATES (default 70), FROM (default 40), SEED
# (default 1), SIZE (default 300: the image size the cache was built with).
# blas_kernels is the OpenBLAS core that ran (OPENBLAS_CORETYPE picks it, else
# OpenBLAS does from the CPU; docs/dat.md). Nothing else should run meanwhile:
# the figures are only comparable within one run of this script on one machine.
set -euo pipefail
if [ $# -lt 4 ] || [ $# -gt 5 ]; then
  sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
datnav=$1 scenes=$2 cache=$3 out=$4 detector=${5:-learned:models/detector-cpu.pt}
updates=${UPDATES:-70} from=${FROM:-40} seed=${SEED:-1} size=${SIZE:-300}
default_variants="ablation-1 ablation-2 ablation-3 ablation-4 ablation-5 ablation-6 ablation-7
  ablation-8 ablation-9 tamsa-avgpool tamsa-transformer tamsa-tcn tamsa-a1 tamsa-a2 tamsa-a3
  tamsa-a4 partially-separated completely-separated"
variants=${VARIANTS:-$default_variants}
[ -x "$datnav" ] || { echo "train-speed: $datnav: not an executable" >&2; exit 2; }
[ -d "$scenes" ] || { echo "train-speed: $scenes: no scene library there" >&2; exit 2; }
[ -d "$cache" ] || { echo "train-speed: $cache: no state cache there" >&2; exit 2; }
if ! [ "$from" -ge 1 ] 2>/dev/null || ! [ "$updates" -gt "$from" ] 2>/dev/null; then
  echo "train-speed: need 1 <= FROM < UPDATES (got FROM=$from UPDATES=$updates)" >&2
  exit 2
fi
# The BLAS line of `datnav version --torch`: "BLAS: OpenBLAS 0.3.21 ... CORE MAX_THREADS=..."
kernels=$("$datnav" version --torch | sed -n 's/^BLAS: OpenBLAS.* \([A-Za-z0-9]*\) MAX_THREADS.*/\1/p')
kernels=${kernels:-unknown}
work=$(mktemp -d)
tmp=$out.tmp
trap 'rm -rf "$work" "$tmp"' EXIT  # a failed run leaves no partial table
echo "variant,blas_kernels,from,updates,env_steps,seconds,steps_per_s" > "$tmp"
for variant in $variants; do
  echo "train-speed: $variant ($updates updates, OpenBLAS $kernels kernels)" >&2
  LP_NUM_THREADS=1 "$datnav" train --scenes "$scenes" --cache "$cache" --out "$work/$variant" \
    --preset cpu --variant "$variant" --seed "$seed" --envs 64 --rollout 32 \
    --updates "$updates" --imitation-updates 0 --val-per-type 0 --threads 1 \
    --size "$size" --detector "$detector" --log-every 1 --checkpoint-every 100000 --quiet
  rate=$(awk -F, -v from="$from" -v to="$updates" -v what="train-speed: $variant" \
    -f "$(dirname "$0")/log-rate.awk" "$work/$variant/log.csv")
  echo "$variant,$kernels,$from,$updates,$rate" >> "$tmp"
  rm -rf "${work:?}/$variant"
done
mv "$tmp" "$out"
cat "$out"
