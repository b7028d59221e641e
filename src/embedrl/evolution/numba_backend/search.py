"""A robot's query of the incremental nearest-two search (``incremental.py``), written
once: ``lookup`` (check the kept set; after a failed check, adopt the nearest training
reading's), then for the robots it could not answer ``queue_scan`` (their rows of the scan's
GEMM), one GEMM over all of them, and ``rescan`` (refill the kept set from the scores).

The fast loop's kernels (``kernels.act``, ``kernels.scan_and_act``) run this sequence for
every sensing robot; ``IncrementalNearestTwo`` runs it for a batch of queries, so the
exactness tests hold the code that runs.  The per-robot state travels in one ``Search``
bundle (``make_search``).
"""

from __future__ import annotations

from collections import namedtuple

import numba
import numpy as np
import torch

from embedrl import kernel_cache  # noqa: F401  (first: kernels cached by all their sources)
from embedrl.evolution.numba_backend.incremental import (
    AnchorSets,
    CentredScores,
    DistinctReadings,
    adopt,
    centre,
    check,
    refill,
    scan_threshold,
    to_pair,
)

Search = namedtuple("Search", "X Y XS first second clip anchor_idx anchor_r anchor_n "
                              "use_anchors mean x_norm_max kept_idx kept_q kept_r n_kept d32 "
                              "aug q_norms cand_v cand_i")
Search.__doc__ = """The search's operands and per-robot state: X [n, D] / Y [n, dim] f32 the
training readings and their images (the translation's), XS [u, D] their distinct rows
(``DistinctReadings``: first, second), clip (alpha clipped), the anchor sets (``AnchorSets``;
use_anchors False: a failed check goes straight to a scan), the scan's centring (mean,
x_norm_max); per robot b its kept neighbours (kept_idx [B, K], kept_q [B, D], kept_r [B],
n_kept [B]) and its last check's float32 distances d32 [B, K]; per queued scan m its GEMM
row aug [B, D + 1] and |qc| q_norms [B]; per part c of a parallel scan its scratch for the
scan's candidates, cand_v [P, u] f32 and cand_i [P, u] (P: numba's most threads), so that
the kernels allocate nothing."""


class _NoAnchors:
    """Where no search runs, or no anchors are kept: one-row placeholders."""
    idx = np.zeros((1, 1), np.int64)
    r, n = np.zeros(1), np.zeros(1, np.int64)


def make_search(*, X: np.ndarray, Y: np.ndarray, distinct: DistinctReadings,
                scores: CentredScores | None, anchors: AnchorSets | None, kept: int,
                robots: int, clip: bool = False) -> Search:
    """The bundle for ``robots`` robots that keep ``kept`` (K) readings each.  ``scores``
    None: no search runs (the identity embedding; one-row placeholders); ``anchors`` None:
    no adoption."""
    D = distinct.X.shape[1]
    # a scan's scratch, one row per part (numba's thread count can only fall below this);
    # one placeholder row where no search runs
    parts, u = (numba.config.NUMBA_NUM_THREADS, distinct.X.shape[0]) if scores is not None \
        else (1, 1)
    A = _NoAnchors if anchors is None else anchors
    return Search(X=X, Y=Y, XS=distinct.X, first=distinct.first, second=distinct.second,
                  clip=bool(clip), anchor_idx=A.idx, anchor_r=A.r, anchor_n=A.n,
                  use_anchors=anchors is not None,
                  mean=np.zeros(D, np.float32) if scores is None else scores.mean,
                  x_norm_max=0.0 if scores is None else scores.x_norm_max,
                  kept_idx=np.zeros((robots, kept), np.int64),
                  kept_q=np.zeros((robots, D), np.float32), kept_r=np.zeros(robots),
                  n_kept=np.zeros(robots, np.int64), d32=np.zeros((robots, kept), np.float32),
                  aug=np.zeros((robots, D + 1), np.float32), q_norms=np.zeros(robots),
                  cand_v=np.zeros((parts, u), np.float32), cand_i=np.zeros((parts, u), np.int64))


@numba.njit(cache=True, inline="always")
def lookup(q, s, b):
    """Robot b's query q [D] from what it keeps: ``check``, and after a failed check from a
    kept set, ``adopt``.  Returns (u1, u2, ok, adopted): the pair over the distinct
    readings (``to_pair`` maps it back) where ok, else robot b needs a scan (and d32[b]
    holds the distances that bound it)."""
    u1, u2, ok = check(q, s.XS, s.kept_idx[b], s.kept_q[b], s.kept_r[b], s.n_kept[b], s.d32[b])
    adopted = False
    if not ok and u1 >= 0 and s.use_anchors:
        u1, u2, ok, s.kept_r[b], s.n_kept[b] = adopt(
            q, s.XS, u1, s.anchor_idx, s.anchor_r, s.anchor_n, s.kept_idx[b], s.kept_q[b],
            s.d32[b])
        adopted = ok
    return u1, u2, ok, adopted


@numba.njit(cache=True, inline="always")
def queue_scan(q, s, m):
    """Queue query q [D] as the m-th row of this round's scan: its GEMM row s.aug[m] and
    |qc| s.q_norms[m]."""
    s.q_norms[m] = centre(q, s.mean, s.aug[m])


@numba.njit(cache=True, inline="always")
def rescan(q, scores, s, b, m, c):
    """Robot b's scan, queued as row m, from its row of scores [u] (``aug[m] @ aug_t``), in
    part c of the parallel scan (its scratch rows):
    refill its kept set within the bound its failed check gives.  Returns (i1, i2, brute):
    the pair as indices into the training readings, and whether brute force answered."""
    K, D = s.kept_idx.shape[1], s.XS.shape[1]
    threshold = scan_threshold(s.d32[b], s.n_kept[b], K, s.q_norms[m], s.x_norm_max, D)
    u1, u2, s.kept_r[b], s.n_kept[b], brute = refill(
        q, scores, s.q_norms[m], s.x_norm_max, s.XS, threshold, s.kept_idx[b], s.kept_q[b],
        s.cand_v[c], s.cand_i[c])
    i1, i2 = to_pair(u1, u2, s.first, s.second)
    return i1, i2, brute


@numba.njit(cache=True)
def _lookup_all(robots, x, s, pairs, waiting):
    """``lookup`` for rows m of x [M, D] (robot robots[m]); the pairs answered into pairs
    [M, 2], the others queued (``queue_scan``) and listed in waiting.  Returns (number
    queued, adopted)."""
    n_wait = adopted = 0
    for m in range(robots.shape[0]):
        u1, u2, ok, a = lookup(x[m], s, robots[m])
        adopted += a
        if ok:
            pairs[m, 0], pairs[m, 1] = to_pair(u1, u2, s.first, s.second)
        else:
            queue_scan(x[m], s, n_wait)
            waiting[n_wait] = m
            n_wait += 1
    return n_wait, adopted


@numba.njit(cache=True)
def _rescan_all(robots, x, scores, s, pairs, waiting):
    """``rescan`` for the queued rows; returns how many brute force answered."""
    brute = 0
    for row in range(waiting.shape[0]):
        m = waiting[row]
        pairs[m, 0], pairs[m, 1], fell_back = rescan(x[m], scores[row], s, robots[m], row, 0)
        brute += fell_back
    return brute


class IncrementalNearestTwo:
    """Exact nearest two for robots that query again and again (tests, benchmarks): the
    fast loop's own sequence (``lookup``, one GEMM, ``rescan``) over a batch of queries.

    Parameters
    ----------
    X : Tensor [n, D]
        Training readings (float32).
    n_robots : int
        Robots that keep readings each.
    cached : int
        ``K``, readings kept per robot.
    anchors : bool
        Adopt the nearest training reading's kept set after a failed check.

    ``query(robots, x)`` gives, row by row, what ``brute_nearest_two`` gives; ``hits`` of
    ``queries`` were answered from the kept readings, ``brute`` by the brute-force rule.
    """

    def __init__(self, X: torch.Tensor, n_robots: int, cached: int = 64, anchors: bool = True):
        self.distinct = DistinctReadings(X.detach().cpu().numpy())
        self.X = self.distinct.X                          # the search runs over these
        n = self.X.shape[0]
        self.K = min(cached, n)
        self.scores = CentredScores(torch.from_numpy(self.X))
        self.search = make_search(
            X=self.X, Y=np.zeros((1, 1), np.float32), distinct=self.distinct,
            scores=self.scores, anchors=AnchorSets(self.X, self.scores, self.K) if anchors
            else None, kept=self.K, robots=n_robots)
        self.hits = self.queries = self.brute = self.adopted = 0

    def query(self, robots, x) -> np.ndarray:
        """robots [M] distinct ints, x [M, D] readings -> [M, 2] indices into X."""
        robots = np.ascontiguousarray(robots, dtype=np.int64)
        if np.unique(robots).shape[0] != robots.shape[0]:
            raise ValueError("query: each robot at most once a call (its scan needs its own "
                             "check's bound)")
        x = np.ascontiguousarray(x, dtype=np.float32)
        pairs = np.empty((len(robots), 2), np.int64)
        waiting = np.empty(len(robots), np.int64)
        n_wait, adopted = _lookup_all(robots, x, self.search, pairs, waiting)
        self.queries += len(robots)
        self.hits += len(robots) - n_wait
        self.adopted += adopted
        if n_wait:
            scores = torch.mm(torch.from_numpy(self.search.aug[:n_wait]), self.scores.aug_t)
            self.brute += _rescan_all(robots, x, scores.numpy(), self.search, pairs,
                                      waiting[:n_wait])
        return pairs
