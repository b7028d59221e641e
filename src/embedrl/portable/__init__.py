"""Portable mode: the same bytes on any x86-64 CPU with AVX2.

Each numerical library picks its machine code by the CPU it finds when it loads: numba
compiles for the host (and ``fastmath`` lets the vector width group a sum), torch's ATen
kernels and its MKL / oneDNN GEMMs dispatch by ISA, numpy's SIMD loops by the dispatch
targets it finds, OpenBLAS (numpy's, scipy's) by its core type.  Each of them documents an
environment variable that fixes the choice, read once, when the library loads.  So the
pins are set here, by this module (which imports nothing but the standard library), before
numpy, torch or numba are imported, and travel to every process a run starts through the
environment (joblib's workers, submitit's jobs; Ray's workers through ``runtime_env``).

Which mode a process is in is decided once, at its start, from (first found):
its command line's ``portable=true|false``, ``EMBEDRL_PORTABLE=1|0``, then ``DEFAULT``.
``check(wanted)`` then says, in one line, why a run cannot have the mode its config asks
(a library loaded before the pins, a CPU without AVX2); ``machine()`` is what a run folder
records of the process (``machines.jsonl``).  ``python -m embedrl.portable`` prints both.
"""

from __future__ import annotations

import functools
import os
import platform
import sys

# x86-64-v3 (AVX2, FMA, BMI2): every x86-64 CPU sold since 2015 (Intel Haswell, AMD Zen).
PINS = {
    "NUMBA_CPU_NAME": "haswell",
    # numba takes the host's features (AVX-512 included) unless they are named: haswell's own
    "NUMBA_CPU_FEATURES": "+64bit,+avx,+avx2,+bmi,+bmi2,+cmov,+cx16,+f16c,+fma,+fsgsbase,"
                          "+fxsr,+lzcnt,+mmx,+movbe,+pclmul,+popcnt,+rdrnd,+sahf,+sse,+sse2,"
                          "+sse3,+sse4.1,+sse4.2,+ssse3,+x87,+xsave,+xsaveopt",
    "ATEN_CPU_CAPABILITY": "avx2",
    "MKL_CBWR": "AVX2,STRICT",          # conditional numerical reproducibility, any thread count
    "MKL_ENABLE_INSTRUCTIONS": "AVX2",
    "ONEDNN_MAX_CPU_ISA": "AVX2",
    # numpy 2.4's dispatch targets above X86_V3 (a target the CPU lacks is skipped silently)
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
    "OPENBLAS_CORETYPE": "Haswell",
}
# what the pins stand for, in cache keys and folders: a change of the pins is another mode
PIN_SET = "x86-64-v3/1"
DEFAULT = True                          # a process's mode when nothing says otherwise
_MODE = "EMBEDRL_PORTABLE"
_SET_BY_US = "EMBEDRL_PINNED"           # the pins this module set (unset again for portable=false)
_LIBRARIES = ("numpy", "torch", "numba")


def _from_argv(argv) -> bool | None:
    for arg in argv:
        key, _, value = arg.partition("=")
        if key.lstrip("+") == "portable" and value.lower() in ("true", "false"):
            return value.lower() == "true"
    return None


def _from_env() -> bool | None:
    value = os.environ.get(_MODE, "").strip().lower()
    return {"1": True, "true": True, "0": False, "false": False}.get(value)


def configure(argv=()) -> bool:
    """Decide this process's mode and set (or unset) the pins in ``os.environ``.

    Call it before numpy, torch or numba load (``embedrl/__init__.py`` does, and each
    command again with its arguments); where one has loaded, nothing is changed (a process
    pinned by halves would be neither mode) and ``check`` says why.  Returns the mode."""
    mode = _from_argv(argv)
    mode = _from_env() if mode is None else mode
    mode = DEFAULT if mode is None else mode
    if any(name in sys.modules for name in _LIBRARIES):
        return mode
    ours = [n for n in os.environ.get(_SET_BY_US, "").split(",") if n]
    if mode:
        for name, value in PINS.items():
            if os.environ.get(name) != value:
                os.environ[name] = value
                ours.append(name)
    else:
        for name in ours:
            if os.environ.get(name) == PINS.get(name):
                del os.environ[name]
        ours = []
    os.environ[_SET_BY_US] = ",".join(sorted(set(ours)))
    os.environ[_MODE] = "1" if mode else "0"
    return mode


# the commands whose config has the key (Hydra composes it); the others never see it
_HYDRA_APPS = {"embedrl", "embedrl.rl"}


def command_argv(argv: list[str]) -> list[str]:
    """A ``python -m embedrl.X`` command's arguments less ``portable=``, which only the
    Hydra apps take as a config key (the mode is read from it before, by ``configure``)."""
    orig = getattr(sys, "orig_argv", [])
    module = orig[orig.index("-m") + 1] if "-m" in orig[:-1] else "embedrl"
    if module in _HYDRA_APPS:
        return argv
    return [a for a in argv if _from_argv([a]) is None]


def active() -> bool:
    """Whether this process was started portable (its environment says so)."""
    return bool(_from_env())


@functools.lru_cache(maxsize=1)
def _cpu() -> tuple[str, frozenset[str]]:
    name, flags = platform.processor() or platform.machine(), set()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key.strip() == "model name" and name in ("", platform.machine()):
                    name = value.strip()
                elif key.strip() == "flags":
                    flags = set(value.split())
                    break
    except OSError:
        pass
    return name, frozenset(flags)


def _numpy_targets() -> list[str]:
    # lazy: portable mode pins the libraries' dispatch before any of them loads
    from numpy._core import _multiarray_umath as core
    return [t for t in core.__cpu_dispatch__ if core.__cpu_features__.get(t)]


def library_isa(blas: bool = True) -> dict:
    """The code path each loaded library took (OpenBLAS's too, with ``blas``: threadpoolctl
    inspects every loaded library, so only a folder's record asks it)."""
    isa = {}
    if "numba" in sys.modules:
        # lazy: portable mode pins the libraries' dispatch before any of them loads
        from numba.core import config
        isa["numba"] = config.CPU_NAME or "host"
        isa["numba_features"] = "pinned" if config.CPU_FEATURES == PINS["NUMBA_CPU_FEATURES"] \
            else "host"
    if "torch" in sys.modules:
        # lazy: portable mode pins the libraries' dispatch before any of them loads
        import torch
        isa["torch"] = torch.backends.cpu.get_cpu_capability()
    if "numpy" in sys.modules:
        isa["numpy"] = " ".join(_numpy_targets())
    if blas and "numpy" in sys.modules:
        try:
            # lazy: portable mode pins the libraries' dispatch before any of them loads
            from threadpoolctl import threadpool_info
            isa["blas"] = sorted({f"{i.get('internal_api')}:{i.get('architecture', '?')}"
                                  for i in threadpool_info() if i.get("user_api") == "blas"})
        except ImportError:
            pass
    return isa


def check(wanted: bool) -> str | None:
    """Why this process cannot run with ``portable=wanted`` (one line), or None."""
    if active() != wanted:
        if wanted:
            loaded = [n for n in _LIBRARIES if n in sys.modules]
            return ("portable=true, but this process started unpinned: start it with "
                    "portable=true on its command line or EMBEDRL_PORTABLE=1, and import "
                    "embedrl before numpy, torch and numba (loaded here: "
                    f"{', '.join(loaded) or 'none'})")
        return ("portable=false, but this process started pinned (EMBEDRL_PORTABLE=1): "
                "start it with portable=false on its command line or EMBEDRL_PORTABLE=0")
    if not wanted:
        return None
    _, flags = _cpu()
    if flags and not {"avx2", "fma", "bmi2"} <= flags:
        return "portable=true needs an x86-64 CPU with AVX2, FMA and BMI2; this one has not"
    unset = [n for n, v in PINS.items() if os.environ.get(n) != v]
    isa = library_isa(blas=False)
    if isa.get("numba", "haswell") != "haswell" or isa.get("numba_features") == "host":
        unset.append("numba (loaded before its pin)")
    if isa.get("torch", "AVX2") not in ("AVX2",):
        unset.append(f"torch ({isa['torch']})")
    if any(t in isa.get("numpy", "").split() for t in PINS["NPY_DISABLE_CPU_FEATURES"].split()):
        unset.append(f"numpy ({isa['numpy']})")
    if unset:
        return (f"portable=true, but these pins did not take: {', '.join(unset)}; import "
                "embedrl before numpy, torch and numba, or start with EMBEDRL_PORTABLE=1")
    return None


def versions() -> dict:
    # lazy: portable mode pins the libraries' dispatch before any of them loads
    from importlib.metadata import PackageNotFoundError, version
    out = {"python": platform.python_version()}
    for name in ("numpy", "scipy", "torch", "numba", "llvmlite", "scikit-learn", "cma"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            pass
    return out


def machine() -> dict:
    """What a run folder records of the process that computed it: the mode and its pins,
    the CPU, the code path each library took, the library versions."""
    name, flags = _cpu()
    return {"portable": active(), "pin_set": PIN_SET if active() else None,
            "pins": {n: os.environ[n] for n in PINS if n in os.environ},
            "cpu": name, "avx2": "avx2" in flags, "avx512f": "avx512f" in flags,
            "cores": os.cpu_count(), "isa": library_isa(), "versions": versions()}


def environment_lines() -> list[str]:
    """The pins as shell ``export`` lines (a process started with them is portable)."""
    return [f"export {n}='{v}'" for n, v in {**PINS, _MODE: "1"}.items()]
