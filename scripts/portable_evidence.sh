#!/usr/bin/env bash
# results/portable/: five conditions, each a fresh run to 24 evaluations (from), a copy of it
# continued to 48 (to) and a fresh run to 48 (fresh), made with portable=true and a fresh
# EMBEDRL_CACHE for each.  Run from the repository root; OUT (default results/portable) is
# where the folders go: on another machine, OUT=/tmp/check and compare with
#   python scripts/compare_folders.py results/portable /tmp/check
set -euo pipefail
OUT=${OUT:-results/portable}
PY=${PY:-.venv/bin/python}
CONDITIONS=(
  "arena=one_obstacle embedding=isomap sensors=72 dim=2 runs=4"
  "arena=two_obstacles embedding=identity sensors=6 runs=4"
  "arena=two_obstacles embedding=kpca sensors=24 dim=5 runs=3 es=pgpe"
  "arena=one_obstacle embedding=isomap sensors=24 dim=2 runs=3 faults=noise faults.sigma=0.05"
  "arena=one_obstacle embedding=isomap sensors=24 dim=2 runs=2 online=align online.every=2"
)
# a run with a cache of its own; the digests of the readings and fits it made beside its folder
run() {  # run FOLDER ARGS...
  local folder=$1 cache; shift
  cache=$(mktemp -d)
  EMBEDRL_CACHE=$cache $PY -m embedrl "$@" portable=true hydra.run.dir="$folder"
  $PY scripts/compare_folders.py --digest "$cache" > "$folder.cache.sha256"
  rm -rf "$cache"
}
for i in "${!CONDITIONS[@]}"; do
  c=${CONDITIONS[$i]}
  d="$OUT/$i"
  rm -rf "$d"
  # shellcheck disable=SC2086
  run "$d/from" $c max_evals=24
  cp -r "$d/from" "$d/to"
  # shellcheck disable=SC2086
  run "$d/to" $c max_evals=48
  # shellcheck disable=SC2086
  run "$d/fresh" $c max_evals=48
done
