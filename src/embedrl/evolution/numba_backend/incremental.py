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

These are the search's kernels, on one robot; ``search.py`` strings them into a robot's
query (``lookup``, one GEMM over the robots that need a scan, ``rescan``), the one sequence
that the fast loop (``kernels.py``) and ``search.IncrementalNearestTwo`` (tests, benches)
both run.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import torch

from embedrl import kernel_cache  # noqa: F401  (first: kernels cached by all their sources)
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
def _shift(q, kept_q):
    """|q - q0| in float64: how far the reading moved since the last scan."""
    acc = 0.0
    for d in range(q.shape[0]):
        t = np.float64(q[d]) - np.float64(kept_q[d])
        acc += t * t
    return math.sqrt(acc)


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _sqdist32(q, X, j):
    """|q - X[j]|^2 in float32: twice as wide a vector as float64.  Its relative error is
    below ``_F32_ERROR(D)``; ``check`` ranks with it and then measures exactly."""
    acc = np.float32(0.0)
    for d in range(q.shape[0]):
        t = q[d] - X[j, d]
        acc += t * t
    return acc


@numba.njit(cache=True, inline="always")
def _f32_error(D):
    """A bound on the relative error of ``_sqdist32`` over D dims: the difference, the
    square and D - 1 additions in any order, (D + 2) u, doubled for safety (underflow aside,
    which ``check`` adds as an absolute term)."""
    return 2.0 * (D + 2) * _U32


@numba.njit(cache=True, inline="always")
def _keep_two(v, v1, v2):
    """The two smallest of (v1, v2) and v, smallest first."""
    if v < v1:
        return v, v1
    return v1, min(v, v2)


@numba.njit(cache=True)
def _exact_two(q, X, rows, approx, n, cut):
    """The exact nearest two of X[rows[:n]] to q (float64 distances, ties to the lower row),
    measuring only the rows whose approximate value ``approx[k]`` is <= cut (the caller's
    bound: no other row can be one of the two).  Returns (j1, j2, e2), e2 the squared
    distance of the second."""
    j1, j2, e1, e2 = -1, -1, math.inf, math.inf
    for k in range(n):
        if np.float64(approx[k]) > cut:
            continue
        j = rows[k]
        e = _sqdist(q, X, j)
        if j1 < 0 or e < e1 or (e == e1 and j < j1):
            j2, e2 = j1, e1
            j1, e1 = j, e
        elif j2 < 0 or e < e2 or (e == e2 and j < j2):
            j2, e2 = j, e
    if j2 < 0:
        j2, e2 = j1, e1
    return j1, j2, e2


@numba.njit(cache=True)
def check(q, X, kept_idx, kept_q, r, n_kept, d32):
    """The exact nearest pair from the kept readings: (i1, i2, ok), where ok says the
    certificate holds (else a scan is needed, and i1 is the nearest kept reading).

    q [D] float32; X [n, D] the training readings; kept_idx [K] the kept readings' rows
    (in no order); kept_q [D] the reading of the last scan; r the bound on every other
    reading's distance to kept_q; n_kept (0: no scan yet); d32 [K] float32 scratch.

    The certificate: at shift s = |q - q0|, every reading not kept is at least r - s away,
    so if the second nearest kept one is closer than that, the kept pair is the answer.
    The kept readings are ranked in float32 (most of a step's time is these K distances);
    only those within float32's error of the second smallest are measured again in
    float64 and ranked exactly, so the answer is the float64 rule's."""
    if n_kept == 0:
        return -1, -1, False
    D = q.shape[0]
    s = _shift(q, kept_q)
    v1, v2 = np.float32(np.inf), np.float32(np.inf)   # the two smallest float32 values
    for k in range(n_kept):
        v = _sqdist32(q, X, kept_idx[k])
        d32[k] = v
        v1, v2 = _keep_two(v, v1, v2)
    if n_kept == 1:
        v2 = v1
    # the exact two nearest are among the readings whose float32 distance is at most the
    # second smallest's, widened by float32's error both ways (and by underflow)
    cut = np.float64(v2) * (1.0 + 3.0 * _f32_error(D)) + 1e-37
    j1, j2, e2 = _exact_two(q, X, kept_idx, d32, n_kept, cut)
    ok = r == math.inf or (math.sqrt(e2) + s) * (1 + _SLACK) + _SLACK < r
    return j1, j2, ok


@numba.njit(cache=True)
def adopt(q, X, i1, anchor_idx, anchor_r, anchor_n, kept_idx, kept_q, d32):
    """After a failed ``check``: take the kept set that a scan from the nearest kept reading
    x_a would give (``AnchorSets``, precomputed), as if the robot had scanned there, and
    check again; if the nearest changes and fails again, once more from the new nearest.
    Returns (i1, i2, ok, r, n_kept); kept_* and d32 hold the last set taken and checked.

    Why: a robot that drifts out of its kept set mostly drifts along the training readings,
    and the kept set of the training reading it reached is then as good as a fresh scan,
    for the price of copying it (a scan is a GEMM row and a selection over all n)."""
    r, n_kept, ok, i2 = 0.0, 0, False, i1
    for _ in range(2):
        a = i1
        n_kept = anchor_n[a]
        for k in range(n_kept):               # loops, not slices: ``kernels.step_block``
            kept_idx[k] = anchor_idx[a, k]    # runs without numba's runtime (no copies)
        for j in range(kept_q.shape[0]):
            kept_q[j] = X[a, j]
        r = anchor_r[a]
        i1, i2, ok = check(q, X, kept_idx, kept_q, r, n_kept, d32)
        if ok or i1 == a:
            break
    return i1, i2, ok, r, n_kept


@numba.njit(cache=True)
def smallest(scores, threshold, m, cand_v, cand_i):
    """The m smallest of ``scores`` [n] that are <= ``threshold``, by (score, index): they end
    in cand_v[:m], cand_i[:m] in no particular order, except that cand_v[m - 1] is the
    largest of them.  Returns how many scores were <= threshold (all of them are in
    cand[:count] when count < m).  cand_v, cand_i [n] scratch.

    Why not keeping a sorted list while scanning: with a loose threshold 150 to 650 scores
    pass, and each insertion shifts the list (10 us a scan here, against 7 for this
    compress-then-quickselect)."""
    c = 0
    for j in range(scores.shape[0]):       # compress: branch-free, most scores fail
        s = scores[j]
        cand_v[c] = s
        cand_i[c] = j
        c += s <= threshold
    if c < m:
        return c
    lo, hi, kth = 0, c - 1, m - 1          # Hoare quickselect of the kth by (value, index)
    while lo < hi:
        mid = (lo + hi) // 2
        pv, pi = cand_v[mid], cand_i[mid]
        i, j = lo, hi
        while i <= j:
            while cand_v[i] < pv or (cand_v[i] == pv and cand_i[i] < pi):
                i += 1
            while cand_v[j] > pv or (cand_v[j] == pv and cand_i[j] > pi):
                j -= 1
            if i <= j:
                tv, ti = cand_v[i], cand_i[i]
                cand_v[i], cand_i[i] = cand_v[j], cand_i[j]
                cand_v[j], cand_i[j] = tv, ti
                i += 1
                j -= 1
        if kth <= j:
            hi = j
        elif kth >= i:
            lo = i
        else:
            break
    return c


@numba.njit(cache=True)
def refill(q, scores, q_centred_norm, x_norm_max, X, threshold, kept_idx, kept_q, cand_v,
           cand_i):
    """After a full scan from q: keep the K best-scored readings; returns (i1, i2, r,
    n_kept, brute): the exact pair, the bound r on every reading not kept (from q), and
    brute: even the fresh kept set could not certify the pair, so ``brute_nearest_two``
    answered.

    scores [n] float32 ``|Xc_j|^2 - 2 qc.Xc_j`` of the centred readings (one row of the
    scan's GEMM, ``CentredScores``); q_centred_norm = |qc|; x_norm_max = max_j |Xc_j|;
    threshold: only scores <= threshold can be kept (``inf``, or what ``scan_threshold``
    knows from the readings kept before).  Fills kept_idx (in no order) and kept_q; cand_v
    [n] float32 and cand_i [n] int64 are the caller's scratch (it allocates nothing: the scan
    kernel that calls it compiles without numba's runtime).

    Every bound here is the score plus |qc|^2, widened by the rounding of the float32 scores
    and of the centring, eps = 8 (D + 2) u (|qc| + max|Xc|)^2 (about twice the textbook
    bounds together).  Only the kept readings whose score is within 2 eps of the second
    smallest can be the nearest two: those alone are measured exactly."""
    n, D = X.shape
    K = min(kept_idx.shape[0], n)
    m = K + 1 if K < n else K
    found = smallest(scores, np.float32(threshold), m, cand_v, cand_i)
    n_kept = min(K, found)
    qq = q_centred_norm * q_centred_norm
    scale = q_centred_norm + x_norm_max
    eps = 8.0 * (D + 2) * _U32 * scale * scale
    # every reading not kept scores >= min(cand_v[K], threshold) (inf where all are kept)
    lowest = np.float64(cand_v[K]) if K < n and found > K else math.inf
    lowest = min(lowest, np.float64(threshold))
    r = math.inf
    if lowest < math.inf:
        r2 = lowest + qq - eps
        r = math.sqrt(r2) if r2 > 0 else 0.0
    v1, v2 = math.inf, math.inf           # the two smallest kept scores
    for k in range(n_kept):
        kept_idx[k] = cand_i[k]
        v1, v2 = _keep_two(np.float64(cand_v[k]), v1, v2)
    if n_kept == 1:
        v2 = v1
    j1, j2, e2 = _exact_two(q, X, cand_i, cand_v, n_kept, v2 + 2.0 * eps)
    kept_q[:] = q
    if r == math.inf or math.sqrt(e2) * (1 + _SLACK) + _SLACK < r:
        return j1, j2, r, n_kept, False
    j1, j2 = brute_nearest_two(q, X)
    return j1, j2, r, n_kept, True


@numba.njit(cache=True)
def scan_threshold(d32, n_kept, K, q_centred_norm, x_norm_max, D):
    """A score that the K nearest readings to q cannot exceed, from the failed ``check``
    that sent q to a scan: it measured (float32, in d32 [n_kept]) the distances from q to
    the n_kept = K readings kept, so the K nearest are within the largest of them, and their
    scores are below its square (widened by float32's error) - |qc|^2 + eps.  Makes the
    scan's selection a filter that some K to K + 20 scores pass, not hundreds.  ``inf``
    while fewer than K are kept (before the first scan)."""
    if n_kept < K:
        return np.float32(np.inf)
    top = np.float32(0.0)
    for k in range(n_kept):
        top = max(top, d32[k])
    top2 = np.float64(top) * (1.0 + 3.0 * _f32_error(D)) + 1e-37
    scale = q_centred_norm + x_norm_max
    eps = 8.0 * (D + 2) * _U32 * scale * scale
    return np.float32(top2 - q_centred_norm * q_centred_norm + eps)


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
        q = np.ascontiguousarray(q, dtype=np.float32)
        aug = np.empty((q.shape[0], q.shape[1] + 1), np.float32)
        norms = np.array([centre(q[m], self.mean, aug[m]) for m in range(q.shape[0])])
        return torch.mm(torch.from_numpy(aug), self.aug_t, out=out).numpy(), norms


@numba.njit(cache=True)
def centre(q, mean, aug_row):
    """Writes the scan's GEMM row [q - mean, 1] (float32) into aug_row [D + 1]; returns
    |q - mean| (float64), the |qc| of the error bound."""
    acc = 0.0
    for d in range(q.shape[0]):
        c = q[d] - mean[d]
        aug_row[d] = c
        acc += np.float64(c) * np.float64(c)
    aug_row[q.shape[0]] = np.float32(1.0)
    return math.sqrt(acc)


@numba.njit(parallel=True, cache=True)
def _fill_anchors(start, scores, norms, x_norm_max, X, idx, r, n, q_scratch, cand_v, cand_i):
    for m in numba.prange(scores.shape[0]):
        a = start + m
        _, _, r[a], n[a], _ = refill(X[a], scores[m], norms[m], x_norm_max, X,
                                     np.float32(np.inf), idx[a], q_scratch[m], cand_v[m],
                                     cand_i[m])


class AnchorSets:
    """For every training reading x_a [n, D], the kept set that a full scan from x_a gives:
    ``idx`` [n, K] rows (in no order), ``r`` [n] the bound on every other reading's
    distance, ``n`` [n] how many are kept.  A robot whose
    kept set fails takes the set of the training reading nearest to it (``adopt``).
    One scan per training reading, once per embedding (n = 3,000: ~0.1 s)."""

    def __init__(self, X: np.ndarray, scores: CentredScores, K: int, rows: int = 512):
        n, D = X.shape
        self.idx = np.zeros((n, K), np.int64)
        self.r = np.zeros(n)
        self.n = np.zeros(n, np.int64)
        q_scratch = np.empty((rows, D), np.float32)
        cand_v, cand_i = np.empty((rows, n), np.float32), np.empty((rows, n), np.int64)
        for start in range(0, n, rows):
            s, norms = scores.scores(np.ascontiguousarray(X[start:start + rows]))
            _fill_anchors(start, s, norms, scores.x_norm_max, X, self.idx, self.r,
                          self.n, q_scratch, cand_v, cand_i)
