#!/bin/bash
# Issue 9's speed check: whole experiments as a user runs them, the loop of an old commit
# against this checkout, interleaved condition by condition (this machine's speed drifts by
# tens of percent within minutes, so only side-by-side ratios are fair).
#
#   git worktree add --detach /tmp/base212 212cc78     # the reference loop's commit
#   bash scripts/speed_check.sh /tmp/base212            # prints seconds per (tree, condition)
#
# Both sides share one warm cache (run once before timing, so no side pays the fits), and
# each writes to its own folder under $OUT (default /tmp/speed_check).
set -euo pipefail
base=${1:?usage: speed_check.sh <worktree of the old commit>}
here=$(cd "$(dirname "$0")/.." && pwd)
python=${PYTHON:-$here/.venv/bin/python}
out=${OUT:-/tmp/speed_check}
export EMBEDRL_CACHE=${EMBEDRL_CACHE:-$out/cache}
mkdir -p "$out"
conds=("embedding=isomap sensors=72 dim=2 arena=one_obstacle"
       "embedding=identity sensors=72 arena=one_obstacle"
       "embedding=kpca sensors=24 dim=5 arena=two_obstacles")
names=(Isomap.72.2 IBP.72 KernelPCA.24.5)
for i in 0 1 2; do               # warm up: the fits, the compiled kernels
  for tree in "$base" "$here"; do
    # shellcheck disable=SC2086
    PYTHONPATH=$tree/src "$python" -m embedrl ${conds[$i]} runs=1 max_evals=12 \
        hydra.run.dir="$out/warm/$(basename "$tree")/${names[$i]}" > /dev/null 2>&1
  done
done
for i in 0 1 2; do
  for tree in "$base" "$here"; do
    tag=$(basename "$tree")
    rm -rf "$out/$tag/${names[$i]}"
    t0=$(date +%s.%N)
    # shellcheck disable=SC2086  # the condition is several overrides
    PYTHONPATH=$tree/src "$python" -m embedrl ${conds[$i]} runs=20 max_evals=60 \
        hydra.run.dir="$out/$tag/${names[$i]}" > "$out/$tag-${names[$i]}.log" 2>&1
    t1=$(date +%s.%N)
    printf '%s %s %.1f s\n' "$tag" "${names[$i]}" "$(echo "$t1 - $t0" | bc)"
  done
done
