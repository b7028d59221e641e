"""Which outputs each library's dispatch moves, and by how much (docs/reproducibility.md).

Each variant is this machine told to take another code path (an emulated other CPU) through
one library's documented switch, with ``portable=false`` so that nothing else is pinned; its
runs are compared with the same runs on the host's own choices: the readings collected, the
fitted embedding's images, fitness.npy, best_genomes.csv and the CMA-ES sigma of
metrics.csv.  ``python scripts/dispatch_variants.py OUT.csv`` (a few minutes on 2 cores).
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import tempfile
from pathlib import Path

# the environment as it came, before importing embedrl pins this process (and would pass
# its pins on to the runs)
ORIGINAL = dict(os.environ)

import numpy as np  # noqa: E402

from embedrl.cache import loads  # noqa: E402

ROOT = Path(__file__).parents[1]
HASWELL = ("+64bit,+avx,+avx2,+bmi,+bmi2,+cmov,+cx16,+f16c,+fma,+fsgsbase,+fxsr,+lzcnt,+mmx,"
           "+movbe,+pclmul,+popcnt,+rdrnd,+sahf,+sse,+sse2,+sse3,+sse4.1,+sse4.2,+ssse3,+x87,"
           "+xsave,+xsaveopt")
VARIANTS = {
    "host": {},
    "ATEN_CPU_CAPABILITY=avx2": {"ATEN_CPU_CAPABILITY": "avx2"},
    "NPY_DISABLE_CPU_FEATURES=X86_V4..": {"NPY_DISABLE_CPU_FEATURES":
                                          "X86_V4 AVX512_ICL AVX512_SPR"},
    "OPENBLAS_CORETYPE=SkylakeX": {"OPENBLAS_CORETYPE": "SkylakeX"},
    "OPENBLAS_CORETYPE=Zen": {"OPENBLAS_CORETYPE": "Zen"},
    "MKL_ENABLE_INSTRUCTIONS=AVX2": {"MKL_ENABLE_INSTRUCTIONS": "AVX2"},
    "NUMBA_CPU_NAME=haswell": {"NUMBA_CPU_NAME": "haswell", "NUMBA_CPU_FEATURES": HASWELL},
    "1 thread (numba, torch)": {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
}
CONDITIONS = {
    "Isomap.24.2 one_obstacle": ["arena=one_obstacle", "embedding=isomap", "sensors=24",
                                 "dim=2", "runs=2", "max_evals=48"],
    "KernelPCA.24.5+pgpe two_obstacles": ["arena=two_obstacles", "embedding=kpca",
                                          "sensors=24", "dim=5", "runs=2", "max_evals=48",
                                          "es=pgpe"],
}


def run(variant: dict, overrides: list[str], folder: Path) -> dict:
    cache = Path(tempfile.mkdtemp(prefix="variant-cache-"))
    env = {**ORIGINAL, "EMBEDRL_CACHE": str(cache), "EMBEDRL_PORTABLE": "0", **variant}
    subprocess.run([sys.executable, "-m", "embedrl", *overrides, "portable=false",
                    f"hydra.run.dir={folder}"], env=env, check=True, capture_output=True,
                   cwd=ROOT)
    out = {"fitness": np.load(folder / "fitness.npy"),
           "genomes": np.loadtxt(folder / "best_genomes.csv", delimiter=",", skiprows=1),
           "sigma": np.array([float(r["sigma"]) for r in csv.DictReader(
               open(folder / "metrics.csv"))])}
    for path in sorted(cache.rglob("*.pkl")):      # the readings and the fit's images
        value = loads(path.read_bytes())
        out[path.parent.name] = np.asarray(value if path.parent.name == "readings"
                                           else value.Y_, dtype=np.float64)
    return out


def largest(a, b) -> str:
    if a.shape != b.shape:
        return "shape"
    d = float(np.abs(a - b).max())
    return "0" if d == 0 else f"{d:.1e}"


def main(out: str) -> None:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for ci, (cname, overrides) in enumerate(CONDITIONS.items()):
            base = run({}, overrides, Path(tmp) / f"c{ci}" / "host")
            for vi, (vname, variant) in enumerate(VARIANTS.items()):
                got = base if vname == "host" else run(variant, overrides,
                                                       Path(tmp) / f"c{ci}" / f"v{vi}")
                row = {"condition": cname, "variant": vname}
                for key in sorted(base):
                    row[key] = largest(base[key], got[key]) if key in got else "missing"
                rows.append(row)
                print(row, flush=True)
    columns = list(dict.fromkeys(k for r in rows for k in r))
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main(sys.argv[1])
