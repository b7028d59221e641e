#!/bin/bash
# Late generations, old loop against this checkout: 09e8a25's run folders (20 runs, 100
# evaluations) continued to 150 by both, side by side, each condition in turn; start-up
# (imports, the fits from a warm cache, the replay, the pictures) is measured by running each
# side once more on its finished folder, and subtracted.
#
#   git worktree add --detach /tmp/base09 09e8a25
#   bash scripts/late_check.sh /tmp/base09          # prints seconds and the ratio per condition
#
# The best-so-far columns of both sides are compared (they must agree within 1e-4).
set -euo pipefail
base=${1:?usage: late_check.sh <worktree of the old commit>}
here=$(cd "$(dirname "$0")/.." && pwd)
python=${PYTHON:-$here/.venv/bin/python}
out=${OUT:-/tmp/late_check}
export EMBEDRL_CACHE=${EMBEDRL_CACHE:-$out/cache} NUMBA_NUM_THREADS=${NUMBA_NUM_THREADS:-1}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
mkdir -p "$out"
conds=("embedding=isomap sensors=72 dim=2 arena=one_obstacle"
       "embedding=kpca sensors=24 dim=5 arena=two_obstacles")
names=(Isomap.72.2 KernelPCA.24.5)
run() {  # tree folder max_evals -> seconds
  local t0 t1
  t0=$(date +%s.%N)
  # shellcheck disable=SC2086  # the condition is several overrides
  PYTHONPATH=$1/src "$python" -m embedrl ${conds[$i]} runs=20 max_evals=$3 \
      hydra.run.dir="$2" > "$2.log" 2>&1
  t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc
}
for i in 0 1; do                 # the old loop's folders at 100 evaluations (not timed)
  [ -f "$out/start/${names[$i]}/checkpoint.pkl" ] || run "$base" "$out/start/${names[$i]}" 100 > /dev/null
done
for i in 0 1; do
  declare -A took
  for tree in "$base" "$here"; do
    tag=$(basename "$tree")
    rm -rf "$out/$tag/${names[$i]}"
    mkdir -p "$out/$tag"
    cp -r "$out/start/${names[$i]}" "$out/$tag/${names[$i]}"
    whole=$(run "$tree" "$out/$tag/${names[$i]}" 150)
    again=$(run "$tree" "$out/$tag/${names[$i]}" 150)     # finished: start-up alone
    took[$tag]=$(echo "$whole - $again" | bc)
    printf '%s %s: %.1f s, of it start-up %.1f s\n' "$tag" "${names[$i]}" "$whole" "$again"
  done
  old=$(basename "$base"); new=$(basename "$here")
  printf '%s: %.1f s against %.1f s: %.2fx\n' "${names[$i]}" "${took[$old]}" "${took[$new]}" \
      "$(echo "${took[$old]} / ${took[$new]}" | bc -l)"
  "$python" - "$out/$old/${names[$i]}/metrics.csv" "$out/$new/${names[$i]}/metrics.csv" <<'EOF'
import csv, sys
a, b = ([float(r["best_so_far"]) for r in csv.DictReader(open(p))] for p in sys.argv[1:])
worst = max(abs(x - y) for x, y in zip(a, b, strict=True))
print(f"  best-so-far columns: {len(a)} rows, largest difference {worst:.2e}")
EOF
done
