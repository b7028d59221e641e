#!/bin/bash
# Same bytes across a refactor: run folders made by an old commit, continued by the old
# commit and by this checkout, and fresh runs of both, compared file by file
# (metrics.csv, fitness.npy, best_genomes.csv) over reductions, identity, another
# optimizer, faults and online refits.
#
#   git worktree add --detach /tmp/base 3445063
#   bash scripts/identity_check.sh /tmp/base            # both sides, then the comparison
#   PHASE=base bash scripts/identity_check.sh /tmp/base  # only the old commit's folders
#   PHASE=new  bash scripts/identity_check.sh /tmp/base  # only this checkout's, then compare
#
# The old side's folders stay under $OUT (default /tmp/identity_check), so the new side can
# be run again after each change.  Both share one cache (EMBEDRL_CACHE).
set -euo pipefail
base=${1:?usage: identity_check.sh <worktree of the old commit>}
here=$(cd "$(dirname "$0")/.." && pwd)
python=${PYTHON:-$here/.venv/bin/python}
out=${OUT:-/tmp/identity_check}
phase=${PHASE:-all}
first=${FIRST:-36}          # evaluations of the partial folder
last=${LAST:-72}            # evaluations it is continued to, and the fresh runs run to
export NUMBA_NUM_THREADS=${NUMBA_NUM_THREADS:-1} OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
conds=("embedding=isomap sensors=72 dim=2"
       "embedding=identity sensors=6"
       "embedding=kpca sensors=24 dim=5 es=pgpe"
       "embedding=isomap sensors=24 dim=2 faults=noise"
       "embedding=isomap sensors=24 dim=2 online=align online.every=2")
names=(Isomap.72.2 IBP.6 KernelPCA.24.5+pgpe Isomap.24.2+noise Isomap.24.2+align)
run() {  # tree folder evals condition...
  local tree=$1 folder=$2 evals=$3; shift 3
  # shellcheck disable=SC2068  # the condition is several overrides
  PYTHONPATH=$tree/src "$python" -m embedrl $@ runs=2 max_evals="$evals" \
      hydra.run.dir="$folder" > "$folder.log" 2>&1 || { cat "$folder.log"; exit 1; }
}
side() {  # tree tag
  local tree=$1 tag=$2
  for i in "${!conds[@]}"; do
    mkdir -p "$out/$tag/continued" "$out/$tag/fresh"
    rm -rf "$out/$tag/continued/${names[$i]}" "$out/$tag/fresh/${names[$i]}"
    cp -r "$out/partial/${names[$i]}" "$out/$tag/continued/${names[$i]}"
    run "$tree" "$out/$tag/continued/${names[$i]}" "$last" ${conds[$i]}
    run "$tree" "$out/$tag/fresh/${names[$i]}" "$last" ${conds[$i]}
    echo "$tag ${names[$i]} done"
  done
}
if [ "$phase" != new ]; then
  mkdir -p "$out/partial"
  for i in "${!conds[@]}"; do
    rm -rf "$out/partial/${names[$i]}"
    run "$base" "$out/partial/${names[$i]}" "$first" ${conds[$i]}
  done
  side "$base" base
fi
[ "$phase" = base ] && exit 0
side "$here" new
status=0
for kind in continued fresh; do
  for name in "${names[@]}"; do
    for f in metrics.csv fitness.npy best_genomes.csv; do
      if cmp -s "$out/base/$kind/$name/$f" "$out/new/$kind/$name/$f"; then
        echo "same      $kind $name $f"
      else
        echo "DIFFERENT $kind $name $f"; status=1
      fi
    done
  done
done
exit $status
