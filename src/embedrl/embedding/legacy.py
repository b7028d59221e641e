"""What reads the fits that earlier versions pickled (cache entries, a checkpoint's online
refits), in one place: the attributes added to a class since, at the value such a fit had.

``evolution/legacy.py`` reads old folders and checkpoints; this table sits in the embedding
layer because the cache it also serves lies below evolution.  ``Embedding.__setstate__``
reads it, so plain ``pickle.loads`` upgrades too.
"""

from __future__ import annotations

# class -> what a fit pickled before these parameters existed reads: it was fitted exactly
PICKLED_BEFORE = {
    "embedrl.embedding.isomap.Isomap": {"method": "exact", "landmarks": 1000},
    "embedrl.embedding.kpca.KernelPCA": {"method": "exact", "landmarks": 1000},
}


def upgrade_pickled(cls: type, state: dict) -> dict:
    """``state`` (a pickled fit's ``__dict__``) with the attributes ``cls`` (or a class it
    derives from) gained since, where it lacks them."""
    for klass in reversed(cls.__mro__):
        added = PICKLED_BEFORE.get(f"{klass.__module__}.{klass.__qualname__}", {})
        state = {**added, **state}
    return state
