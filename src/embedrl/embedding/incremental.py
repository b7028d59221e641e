"""Exact nearest-two search that remembers, per robot, where its last full scan looked.

A robot's readings change little from one step to the next, so the training readings
nearest to it do too.  After a full scan from reading ``q0`` a robot keeps the ``K``
training readings with the smallest scan scores and ``r``, a lower bound on the distance
from ``q0`` to every reading it did not keep.  At a new reading ``q`` every reading not kept
is at least ``r - |q - q0|`` away (triangle inequality).  So if the second nearest of the
kept ones is closer than that, the kept pair IS the exact answer and no scan is needed;
otherwise the robot scans again.  On first-generation policies the test holds on 70 to
90 % of the sensing steps for K = 16 to 128 (issue 9; ``bench evolve`` prints the rate).

What "exact" means here: the nearest and second-nearest training readings by Euclidean
distance computed directly in float64 from the float32 readings, ties to the lower index.
``brute_nearest_two`` is that rule written plainly; tests hold these kernels to it.  The
full scan ranks by float32 scores ``|Xc_j|^2 - 2 qc.Xc_j`` of centred readings (as
``projection.ExactSearch``); ``r`` subtracts a bound on their rounding error, so a reading
that the float32 scores mis-rank can never hide outside the kept set.

Training readings can repeat exactly (with 6 sonars, every reading whose six see nothing
is the same all-ones row): more than K copies tied at the nearest distance would defeat the
certificate.  So the search runs over the distinct readings (``DistinctReadings``), in the
order of their first copies, and ``to_pair`` maps its answer back: two copies of the
nearest reading where it has two (they tie, and the lower indices win), else the first
copies of the nearest two.  The same rule as brute force over all readings.

The kernels work on one robot (numba, called from the step kernels of ``evolution/fast.py``);
the scan's GEMM runs batched over every robot that needs one in a step.
``IncrementalNearestTwo`` drives them for a batch of robots (tests, benches).
"""

from __future__ import annotations

import math

import numba
import numpy as np
import torch

from embedrl.embedding.projection import ExactSearch

_U32 = 2.0 ** -24          # float32 unit roundoff
_SLACK = 1e-9              # float64 slack on the certificate (distances of order 0.1 to 10)


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _sqdist(q, X, j):
    """|q - X[j]|^2 in float64 from float32 (the one distance every kernel here uses, so
    that equal distances compare equal; reassociated so that it vectorises)."""
    acc = 0.0
    for d in range(q.shape[0]):
        t = np.float64(q[d]) - np.float64(X[j, d])
        acc += t * t
    return acc


@numba.njit(cache=True)
def brute_nearest_two(q, X):
    """The exact rule itself: indices of the two nearest rows of X [n, D] to q [D]
    (float64 distances, ties to the lower index).  Also the fall-back of a failed scan."""
    i1, i2 = -1, -1
    d1, d2 = math.inf, math.inf
    for j in range(X.shape[0]):
        acc = _sqdist(q, X, j)
        if acc < d1:
            i2, d2 = i1, d1
            i1, d1 = j, acc
        elif acc < d2:
            i2, d2 = j, acc
    if i2 < 0:
        i2 = i1
    return i1, i2


@numba.njit(cache=True)
def check(q, kept_x, kept_idx, kept_q, r, n_kept, d2):
    """The exact nearest pair from the kept readings, or (-1, -1) when the certificate
    fails and a scan is needed.

    q [D] float32; kept_x [D, K] the kept readings, transposed so that the distance loop
    vectorises over K (gathering rows of X instead was 1.5 to 4 times slower here);
    kept_idx [K] their indices; kept_q [D] the reading of the last scan; r its bound;
    n_kept (0: no scan yet); d2 [K] float64 scratch, left holding the kept readings'
    squared distances to q."""
    if n_kept == 0:
        return -1, -1
    shift = 0.0
    for d in range(q.shape[0]):
        t = np.float64(q[d]) - np.float64(kept_q[d])
        shift += t * t
    for k in range(n_kept):
        d2[k] = 0.0
    for d in range(q.shape[0]):
        qd = np.float64(q[d])
        for k in range(n_kept):
            t = qd - np.float64(kept_x[d, k])
            d2[k] += t * t
    k1, k2 = -1, -1                       # the two smallest, ties to the lower index
    for k in range(n_kept):
        v, j = d2[k], kept_idx[k]
        if k1 < 0 or v < d2[k1] or (v == d2[k1] and j < kept_idx[k1]):
            k2 = k1
            k1 = k
        elif k2 < 0 or v < d2[k2] or (v == d2[k2] and j < kept_idx[k2]):
            k2 = k
    if k2 < 0:
        k2 = k1
    if r == math.inf or (math.sqrt(d2[k2]) + math.sqrt(shift)) * (1 + _SLACK) + _SLACK < r:
        return kept_idx[k1], kept_idx[k2]
    return -1, -1


@numba.njit(cache=True)
def refill(q, scores, q_centred_norm, x_norm_max, X, threshold, kept_x, kept_idx, kept_q,
           sel_v, sel_i, d2):
    """After a full scan from q: keep the K best-scored readings; returns (i1, i2, r,
    n_kept, brute), the exact pair and the new bound (brute: even the fresh kept set could
    not certify the pair, so ``brute_nearest_two`` answered).

    scores [n] float32 ``|Xc_j|^2 - 2 qc.Xc_j`` of the centred readings (one row of the
    scan's GEMM, ``CentredScores``); q_centred_norm = |qc|; x_norm_max = max_j |Xc_j|;
    threshold: only scores <= threshold can be kept (``inf``, or what ``scan_threshold``
    knows from the readings kept before); sel_v, sel_i [K + 1] and d2 [K] scratch."""
    n, D = X.shape
    K = min(kept_idx.shape[0], n)
    m = K + 1 if K < n else K
    for k in range(m):
        sel_v[k] = np.float32(np.inf)
        sel_i[k] = -1
    found = 0
    threshold = np.float32(threshold)
    limit = min(threshold, sel_v[m - 1])   # a local: the loop is mostly one compare
    for j in range(n):                      # the m smallest scores <= threshold, kept sorted
        s = scores[j]
        if s < limit or (s == threshold and s < sel_v[m - 1]):
            found += 1
            k = m - 1
            while k > 0 and sel_v[k - 1] > s:
                sel_v[k] = sel_v[k - 1]
                sel_i[k] = sel_i[k - 1]
                k -= 1
            sel_v[k] = s
            sel_i[k] = j
            limit = min(threshold, sel_v[m - 1])
    n_kept = min(K, found)
    # every reading not kept scores >= min(sel_v[K], threshold) (inf where all are kept);
    # its squared distance is its score + |qc|^2 up to the rounding of the float32 scores
    # and of the centring, bounded by eps = 8 (D + 2) u (|qc| + max|Xc|)^2 (about twice the
    # textbook bounds together)
    lowest = np.float64(sel_v[K]) if K < n else math.inf
    lowest = min(lowest, np.float64(threshold))
    r = math.inf
    if lowest < math.inf:
        scale = q_centred_norm + x_norm_max
        eps = 8.0 * (D + 2) * _U32 * scale * scale
        r2 = lowest + q_centred_norm * q_centred_norm - eps
        r = math.sqrt(r2) if r2 > 0 else 0.0
    kept_idx[:n_kept] = sel_i[:n_kept]
    for d in range(D):
        for k in range(n_kept):
            kept_x[d, k] = X[sel_i[k], d]
    kept_q[:] = q
    i1, i2 = check(q, kept_x, kept_idx, kept_q, r, n_kept, d2)
    if i1 >= 0:
        return i1, i2, r, n_kept, False
    i1, i2 = brute_nearest_two(q, X)
    return i1, i2, r, n_kept, True


@numba.njit(cache=True)
def scan_threshold(n_kept, d2, q_centred_norm, x_norm_max, D):
    """A score below which the K nearest must lie, from a failed ``check`` (its d2 holds the
    distances to the readings kept before): those n_kept readings are within max(d2), so
    the K nearest are too, and their scores are below max(d2) - |qc|^2 + eps.  Makes the
    scan's selection a filter.  ``inf`` with nothing kept yet."""
    if n_kept == 0:
        return np.float32(np.inf)
    top = 0.0
    for k in range(n_kept):
        top = max(top, d2[k])
    scale = q_centred_norm + x_norm_max
    eps = 8.0 * (D + 2) * _U32 * scale * scale
    return np.float32(top - q_centred_norm * q_centred_norm + eps)


@numba.njit(cache=True, inline="always")
def to_pair(u1, u2, first, second):
    """Indices into the training readings of the nearest pair found over the distinct ones."""
    if second[u1] >= 0:
        return first[u1], second[u1]
    return first[u1], first[u2]


class DistinctReadings:
    """The distinct rows of X [n, D] in the order of their first copies: ``X`` [u, D],
    ``first`` [u] and ``second`` [u] (the index of the second copy, -1 if none)."""

    def __init__(self, X: np.ndarray):
        X = np.ascontiguousarray(X, dtype=np.float32)
        _, first, inverse = np.unique(X, axis=0, return_index=True, return_inverse=True)
        inverse = inverse.reshape(-1)
        by_first = np.argsort(first, kind="stable")          # group order = first-copy order
        rank = np.empty_like(by_first)
        rank[by_first] = np.arange(len(by_first))
        group = rank[inverse]                                 # [n] group of each row
        order = np.argsort(group, kind="stable")              # rows grouped, lower index first
        starts = np.searchsorted(group[order], np.arange(len(first)))
        counts = np.bincount(group, minlength=len(first))
        self.first = order[starts].astype(np.int64)
        self.second = np.where(counts >= 2, order[np.minimum(starts + 1, len(order) - 1)], -1
                               ).astype(np.int64)
        self.X = np.ascontiguousarray(X[self.first])


class CentredScores:
    """The full scan's operands, ``projection.ExactSearch``'s: the training readings centred
    on their ``mean`` (centring shrinks the cancellation in the score
    ``|Xc_j|^2 - 2 qc.Xc_j``) and augmented to ``aug_t`` [D + 1, n] (rows ``-2 Xc`` and
    ``|Xc|^2``); plus ``x_norm_max`` = max_j |Xc_j| for the error bound."""

    def __init__(self, X: torch.Tensor):
        X = X.detach().cpu().float()
        exact = ExactSearch(X, block=X.shape[0])   # one block: no padding columns
        self.mean = exact.mean.numpy()
        self.aug_t = exact.X_aug_t.contiguous()
        self.x_norm_max = float(torch.linalg.vector_norm((X - exact.mean).double(), dim=1).max())

    def scores(self, q: np.ndarray, out: torch.Tensor | None = None):
        """q [M, D] float32 -> (scores [M, n] float32, |qc| [M] float64), numpy."""
        qc = torch.from_numpy(q) - torch.from_numpy(self.mean)
        aug = torch.cat((qc, torch.ones(qc.shape[0], 1)), dim=1)
        return (torch.mm(aug, self.aug_t, out=out).numpy(),
                torch.linalg.vector_norm(qc.double(), dim=1).numpy())


class IncrementalNearestTwo:
    """Exact nearest two for robots that query again and again (tests, benchmarks).

    Parameters
    ----------
    X : Tensor [n, D]
        Training readings (float32).
    n_robots : int
        Robots that keep readings each.
    cached : int
        ``K``, readings kept per robot.

    ``query(robots, x)`` gives, row by row, what ``brute_nearest_two`` gives; ``hits`` of
    ``queries`` were answered from the kept readings, ``brute`` by the brute-force rule.
    """

    def __init__(self, X: torch.Tensor, n_robots: int, cached: int = 64):
        self.distinct = DistinctReadings(X.detach().cpu().numpy())
        self.X = self.distinct.X                          # the search runs over these
        n, D = self.X.shape
        self.K = K = min(cached, n)
        self.scores = CentredScores(torch.from_numpy(self.X))
        self.kept_x = np.zeros((n_robots, D, K), np.float32)
        self.kept_idx = np.zeros((n_robots, K), np.int64)
        self.kept_q = np.zeros((n_robots, D), np.float32)
        self.r = np.zeros(n_robots)
        self.n_kept = np.zeros(n_robots, np.int64)
        self.hits = self.queries = self.brute = 0

    def query(self, robots, x) -> np.ndarray:
        """robots [M] ints, x [M, D] readings -> [M, 2] indices into X."""
        x = np.ascontiguousarray(x, dtype=np.float32)
        pairs = np.empty((len(robots), 2), np.int64)
        d2 = np.empty((len(robots), self.K), np.float64)
        sel_v, sel_i = np.empty(self.K + 1, np.float32), np.empty(self.K + 1, np.int64)
        misses = []
        for m, b in enumerate(robots):
            pairs[m] = check(x[m], self.kept_x[b], self.kept_idx[b], self.kept_q[b],
                             self.r[b], self.n_kept[b], d2[m])
            if pairs[m, 0] < 0:
                misses.append(m)
        self.queries += len(robots)
        self.hits += len(robots) - len(misses)
        first, second = self.distinct.first, self.distinct.second
        for m in range(len(robots)):
            if pairs[m, 0] >= 0:
                pairs[m] = to_pair(pairs[m, 0], pairs[m, 1], first, second)
        if misses:
            s = self.scores
            scores, norms = s.scores(x[misses])
            D = self.X.shape[1]
            for row, m in enumerate(misses):
                b = robots[m]
                threshold = scan_threshold(self.n_kept[b], d2[m], norms[row], s.x_norm_max, D)
                i1, i2, self.r[b], self.n_kept[b], brute = refill(
                    x[m], scores[row], norms[row], s.x_norm_max, self.X, threshold,
                    self.kept_x[b], self.kept_idx[b], self.kept_q[b], sel_v, sel_i, d2[m])
                self.brute += int(brute)
                pairs[m] = to_pair(i1, i2, first, second)
        return pairs
