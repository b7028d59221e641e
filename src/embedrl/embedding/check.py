"""``check_embedding``: the conformance check a plugin author runs on their class.

    from embedrl.embedding import check_embedding
    check_embedding(MyEmbedding)            # or an instance: check_embedding(MyEmbedding(dim=3))

Like scikit-learn's ``check_estimator`` and torchrl's ``check_env_specs``: each check below
is run in turn, and the first that fails raises ``EmbeddingCheckError`` naming it and why
(``"deterministic: two fits on the same readings gave different images (...)"``).  Returns
the checks' results, ``{name: "passed" | "skipped: why"}``.  The suite runs it on every
registered embedding, the example plugins included.
"""

from __future__ import annotations

import json
import pickle
import subprocess
import sys

import torch

from embedrl.cache import key_of
from embedrl.embedding.base import Embedding
from embedrl.embedding.fitted import key_parts, readings_digest
from embedrl.sim import Physics


class EmbeddingCheckError(AssertionError):
    """A check that an embedding failed; the message starts with the check's name."""


def check_embedding(embedding: type[Embedding] | Embedding, readings: torch.Tensor | None = None,
                    across_processes: bool = False) -> dict[str, str]:
    """Run every check on ``embedding`` (a class, built with ``dim=2``, or an instance,
    whose parameters are kept); ``readings`` [n, D] in [0, 1] (default: 400 collected
    readings of 24 sonars).  ``across_processes`` also computes the fit's cache key in a
    fresh Python process (the class must be importable there)."""
    proto = embedding(dim=2) if isinstance(embedding, type) else embedding
    if not isinstance(proto, Embedding):
        raise EmbeddingCheckError(f"not an Embedding: {type(proto).__name__} does not subclass "
                                  "embedrl.embedding.Embedding")
    X = _default_readings() if readings is None else torch.as_tensor(readings).float()
    state = {"X": X, "proto": proto, "across": across_processes}
    results = {}
    for name, check in CHECKS.items():
        try:
            outcome = check(state)
        except EmbeddingCheckError:
            raise
        except Exception as exc:        # the check itself could not run: the class failed it
            raise EmbeddingCheckError(f"{name}: {type(exc).__name__}: {_first_line(exc)}") \
                from exc
        results[name] = outcome or "passed"
    return results


def _fresh(state) -> Embedding:
    proto = state["proto"]
    return type(proto)(**proto.get_params())


def _fail(check: str, why: str):
    raise EmbeddingCheckError(f"{check}: {why}")


def _fitted(state) -> Embedding:
    if "fitted" not in state:
        state["fitted"] = _fresh(state).fit(state["X"])
    return state["fitted"]


def _new_readings(state, n: int = 64) -> torch.Tensor:
    g = torch.Generator().manual_seed(1)
    X = state["X"]
    return (X[torch.randint(0, X.shape[0], (n,), generator=g)]
            + 0.02 * torch.randn(n, X.shape[1], generator=g)).clamp(0, 1)


# -- the checks, in order -------------------------------------------------------------------
def _no_work_in_init(state):
    emb = _fresh(state)
    fitted = sorted(k for k in vars(emb) if k.endswith("_") and not k.startswith("_"))
    if fitted:
        _fail("no_work_in_init", f"__init__ set fitted attributes {fitted}: store the "
              "constructor's arguments only, and fit in _embed")


def _params_round_trip(state):
    params = state["proto"].get_params()
    again = type(state["proto"])(**params).get_params()
    if again != params:
        _fail("params_round_trip", f"get_params() {params} built an embedding whose "
              f"get_params() is {again}: store each argument under its own name")


def _fit_returns_self(state):
    emb = _fresh(state)
    out = emb.fit(state["X"])
    if out is not emb:
        _fail("fit_returns_self", f"fit returned {type(out).__name__}, not the embedding")
    state["fitted"] = emb


def _fitted_attributes(state):
    emb, X = _fitted(state), state["X"]
    for attr in ("X_", "Y_", "y_min_", "y_range_", "n_features_in_"):
        if not hasattr(emb, attr):
            _fail("fitted_attributes", f"after fit there is no {attr}")
    if tuple(emb.Y_.shape) != (X.shape[0], emb.dim):
        _fail("fitted_attributes", f"Y_ has shape {list(emb.Y_.shape)}, expected "
              f"{[X.shape[0], emb.dim]}")
    if not (torch.isfinite(emb.Y_).all() and emb.Y_.min() >= 0 and emb.Y_.max() <= 1):
        _fail("fitted_attributes", "Y_ is not finite and scaled to [0, 1]")


def _deterministic(state):
    X, new = state["X"], _new_readings(state)
    a, b = _fresh(state).fit(X), _fresh(state).fit(X)
    if not torch.equal(a.Y_, b.Y_):
        worst = float((a.Y_ - b.Y_).abs().max())
        _fail("deterministic", f"two fits on the same readings gave different images (by up "
              f"to {worst:.3g}): seed every random choice from the parameters")
    if not torch.equal(a.transform(new), b.transform(new)):
        _fail("deterministic", "two equal fits translate the same readings differently")


def _transform_shapes(state):
    emb, X = _fitted(state), state["X"]
    for n in (1, 64):
        y = emb.transform(_new_readings(state, n))
        if tuple(y.shape) != (n, emb.dim) or y.dtype != torch.float32:
            _fail("transform_shapes", f"transform of [{n}, {X.shape[1]}] gave {y.dtype} "
                  f"{list(y.shape)}, expected float32 [{n}, {emb.dim}]")
        if not torch.isfinite(y).all() or y.min() < -1 or y.max() > 2:
            _fail("transform_shapes", f"transform gave values in [{float(y.min()):.3g}, "
                  f"{float(y.max()):.3g}], expected about [0, 1] (finite)")


def _training_readings_translate(state):
    emb, X = _fitted(state), state["X"]
    if emb.projection != "line":
        return "skipped: projection is not the paper's line (a native map need not)"
    y = emb.transform(X[:50])
    if not torch.allclose(y, emb.Y_[:50], atol=1e-5):
        worst = float((y - emb.Y_[:50]).abs().max())
        _fail("training_readings_translate", f"training readings translate to images up to "
              f"{worst:.3g} from their own (each is its own nearest reading)")


def _transform_reads_its_input(state):
    emb = _fitted(state)
    new = _new_readings(state)
    y = emb.transform(new)
    if torch.equal(y, y[:1].expand_as(y)):
        _fail("transform_reads_its_input", "transform gave every reading the same image")
    if torch.equal(emb.transform(new.flip(0)), y):
        _fail("transform_reads_its_input", "transform gave the same images when the readings "
              "were reversed")


def _wrong_feature_count(state):
    emb, X = _fitted(state), state["X"]
    for shape in ((4, X.shape[1] + 1), (X.shape[1],)):
        try:
            emb.transform(torch.rand(*shape))
        except ValueError as exc:
            if "\n" in str(exc).strip():
                _fail("wrong_feature_count", f"the error is not one line: {str(exc)!r}")
            continue
        _fail("wrong_feature_count", f"transform took readings of shape {list(shape)} after "
              f"a fit on {X.shape[1]} sensors (expected a ValueError)")


def _non_finite_readings(state):
    X = state["X"].clone()
    X[3, 0] = float("nan")
    try:
        _fresh(state).fit(X)
        _fail("non_finite_readings", "fit took readings with a NaN (expected a ValueError)")
    except ValueError:
        pass
    emb = _fitted(state)
    for bad in (float("nan"), float("inf")):
        x = _new_readings(state, 4)
        x[1, 1] = bad
        try:
            emb.transform(x)
        except ValueError:
            continue
        _fail("non_finite_readings", f"transform took a reading with {bad} (expected a "
              "ValueError)")


def _cache_key_stable(state):
    parts = _key_parts(state["proto"], state["X"])
    try:
        json.dumps(parts, sort_keys=True)
    except TypeError as exc:
        _fail("cache_key_stable", f"get_params() holds a value that is no plain JSON "
              f"({_first_line(exc)}): its cache key would depend on repr()")
    text = json.dumps(parts, sort_keys=True)
    if " at 0x" in text:
        _fail("cache_key_stable", "get_params() holds an object's address: its cache key "
              "changes from process to process")
    if not state["across"]:
        return None
    cls = type(state["proto"])
    if cls.__module__ == "__main__":
        return "skipped: the class lives in __main__, which a fresh process cannot import"
    code = ("import json, sys, importlib\n"
            "from embedrl.cache import key_of\n"
            "from embedrl.embedding.fitted import key_parts\n"
            "from embedrl.embedding.plugins import activate\n"
            "activate()\n"
            "mod, name, params, digest, shape = json.loads(sys.stdin.read())\n"
            "cls = getattr(importlib.import_module(mod), name)\n"
            "print(key_of(key_parts(cls(**params), digest, shape)))\n")
    payload = json.dumps([cls.__module__, cls.__qualname__, state["proto"].get_params(),
                          parts["readings"], parts["shape"]])
    r = subprocess.run([sys.executable, "-c", code], input=payload, capture_output=True,
                       text=True, timeout=300)
    if r.returncode != 0:
        _fail("cache_key_stable", f"a fresh process could not rebuild {cls.__qualname__}: "
              f"{r.stderr.strip().splitlines()[-1] if r.stderr.strip() else r.returncode}")
    if r.returncode != 0 or r.stdout.strip() != key_of(parts):
        _fail("cache_key_stable", f"a fresh process computes another cache key "
              f"({r.stdout.strip() or _first_line(r.stderr)} against {key_of(parts)})")


def _pickles(state):
    emb = _fitted(state)
    new = _new_readings(state)
    again = pickle.loads(pickle.dumps(emb))
    if not torch.equal(again.transform(new), emb.transform(new)):
        _fail("pickles", "a pickled and unpickled fit translates readings differently")


def _moves_to_cuda(state):
    if not torch.cuda.is_available():
        return "skipped: no CUDA device here"
    emb = _fitted(state)
    new = _new_readings(state)
    y = emb.transform(new.cuda())
    if y.device.type != "cuda":
        _fail("moves_to_cuda", f"transform of CUDA readings came back on {y.device}")
    if not torch.allclose(y.cpu(), emb.transform(new), atol=1e-4):
        _fail("moves_to_cuda", "CUDA and CPU translate the same readings differently")


# -- helpers --------------------------------------------------------------------------------
# every check, in the order they run: a name (the failure's first word) and its function
CHECKS = {"no_work_in_init": _no_work_in_init, "params_round_trip": _params_round_trip,
          "fit_returns_self": _fit_returns_self, "fitted_attributes": _fitted_attributes,
          "deterministic": _deterministic, "transform_shapes": _transform_shapes,
          "training_readings_translate": _training_readings_translate,
          "transform_reads_its_input": _transform_reads_its_input,
          "wrong_feature_count": _wrong_feature_count,
          "non_finite_readings": _non_finite_readings, "cache_key_stable": _cache_key_stable,
          "pickles": _pickles, "moves_to_cuda": _moves_to_cuda}


def _key_parts(emb: Embedding, X: torch.Tensor) -> dict:
    return key_parts(emb, readings_digest(X), list(X.shape))


def _default_readings() -> torch.Tensor:
    # lazy: embedding.collect loads numba, scipy; this module does not
    from embedrl.embedding.collect import collect_readings, readings_for
    small = {"arena": "collect", "robots": 16, "pool": 3000, "n_d": 400, "hold_min": 0.5,
             "hold_max": 2.0, "seed": 0}
    return readings_for(collect_readings(small, Physics()), 24)


def _first_line(exc) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__

