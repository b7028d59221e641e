#!/usr/bin/env bash
# The suite's tests on data made elsewhere (results/, committed numbers), run unpinned
# (EMBEDRL_PORTABLE=0) on this machine's own code paths and under emulated other machines
# (one library told to take another path), then pinned: which pass, which fail
# (docs/reproducibility.md). From the repository root: bash scripts/emulated_suite.sh
set -u
PY=${PY:-.venv/bin/python}
FILES="tests/test_legacy.py tests/test_laps.py tests/test_report_stats.py tests/test_optimizers.py tests/test_portable_evidence.py"
HASWELL="+64bit,+avx,+avx2,+bmi,+bmi2,+cmov,+cx16,+f16c,+fma,+fsgsbase,+fxsr,+lzcnt,+mmx,+movbe,+pclmul,+popcnt,+rdrnd,+sahf,+sse,+sse2,+sse3,+sse4.1,+sse4.2,+ssse3,+x87,+xsave,+xsaveopt"
run() {  # run NAME ENV...
  local name=$1; shift
  line=$(env "$@" $PY -m pytest -p no:cacheprovider -n 2 $FILES 2>&1 | grep -E "[0-9]+ (passed|failed)" | tail -1)
  echo "$name | $line"
}
run "host, unpinned" EMBEDRL_PORTABLE=0
run "ATEN_CPU_CAPABILITY=avx2" EMBEDRL_PORTABLE=0 ATEN_CPU_CAPABILITY=avx2
run "NPY_DISABLE_CPU_FEATURES=X86_V4 AVX512_ICL AVX512_SPR" EMBEDRL_PORTABLE=0 "NPY_DISABLE_CPU_FEATURES=X86_V4 AVX512_ICL AVX512_SPR"
run "OPENBLAS_CORETYPE=SkylakeX" EMBEDRL_PORTABLE=0 OPENBLAS_CORETYPE=SkylakeX
run "OPENBLAS_CORETYPE=Zen" EMBEDRL_PORTABLE=0 OPENBLAS_CORETYPE=Zen
run "MKL_ENABLE_INSTRUCTIONS=AVX2" EMBEDRL_PORTABLE=0 MKL_ENABLE_INSTRUCTIONS=AVX2
run "NUMBA_CPU_NAME=haswell" EMBEDRL_PORTABLE=0 NUMBA_CPU_NAME=haswell NUMBA_CPU_FEATURES=$HASWELL
run "portable (all pinned)" EMBEDRL_PORTABLE=1
