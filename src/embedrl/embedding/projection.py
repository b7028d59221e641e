"""The paper's out-of-sample rule (section IV-B) and the nearest-neighbour search behind it.

For a new reading ``x``, find the nearest and second-nearest training readings ``x'``,
``x''``; project ``x`` onto the line through them,
``alpha = (x - x') . (x'' - x') / |x'' - x'|^2``, and give ``y = y' + alpha (y'' - y')``.

Exact search is one matrix product per chunk: ranking by ``|X_j|^2 - 2 x . X_j`` needs no
``|x|^2`` and no square root (``cdist`` computes both, then ``topk`` sorts; we skip both).
Chunks bound the memory at large B (``chunk * n`` scores at a time).
"""

from __future__ import annotations

from embedrl import lazy

# lazy: torch on first use; the command line builds the embeddings to check their parameters
torch = lazy.module("torch")

_SCORES_PER_CHUNK = 1 << 23   # at most 8M floats = 32 MiB of scores at a time
_CHUNK_ROWS = 1024            # and at most this many queries: the scores stay cache-friendly
_SMALL_BATCH = 64             # below this, the block trick costs more ops than it saves
_CANDIDATES = 2               # per query, re-ranked on exact distances


class ExactSearch:
    """Exhaustive nearest-neighbour candidates over training readings ``X`` [n, D].

    Why not ``cdist`` + ``topk``: ``cdist`` also computes ``|x|^2`` and square roots that the
    ranking does not need, and ``topk`` (like ``min`` with indices) is several times slower
    than a value-only ``amin``.  So: one GEMM of ``[x, 1]`` with the precomputed
    ``[-2 X, |X|^2]`` gives the ranking score ``|X_j|^2 - 2 x . X_j``; the columns are cut
    into blocks and a value-only ``amin`` gives each block's best; the overall two best lie
    in the two best blocks, so only those two blocks' scores are searched further.  The data are
    centred first (distances do not change, the cancellation in the score shrinks) and the
    pair is ordered on directly computed distances.
    """

    def __init__(self, X: torch.Tensor, block: int = 64, k: int = _CANDIDATES):
        n = X.shape[0]
        self.n, self.k = n, min(k, n)
        self.block = block
        self.n_blocks = -(-n // block)
        self.mean = X.mean(dim=0)
        Xc = X - self.mean
        aug = torch.cat((-2.0 * Xc, (Xc * Xc).sum(dim=1, keepdim=True)), dim=1)
        pad = self.n_blocks * block - n
        if pad:  # padding rows score 1e30: never chosen
            filler = torch.zeros(pad, aug.shape[1], dtype=X.dtype, device=X.device)
            filler[:, -1] = 1e30
            aug = torch.cat((aug, filler))
        self.X_aug_t = aug.T

    def scores(self, x: torch.Tensor) -> torch.Tensor:
        ones = torch.ones(x.shape[0], 1, device=x.device, dtype=x.dtype)
        return torch.cat((x - self.mean, ones), dim=1) @ self.X_aug_t   # [B, n_blocks * block]

    def candidates(self, x: torch.Tensor) -> torch.Tensor:
        """[B, k] indices whose best two by exact distance are the nearest two."""
        scores = self.scores(x)
        if self.n_blocks <= 2 or x.shape[0] <= _SMALL_BATCH:
            # few queries: per-op overhead, not memory, dominates; one topk is fewer ops
            return scores[:, : self.n].topk(self.k, dim=1, largest=False).indices
        B, bs = x.shape[0], self.block
        blocks = scores.view(B, self.n_blocks, bs)
        best = _two_smallest(blocks.amin(dim=2))                            # [B, 2]
        inside = blocks.gather(1, best[:, :, None].expand(-1, -1, bs)).view(B, 2 * bs)
        if self.k == 2:
            top = _two_smallest(inside)
        else:
            top = inside.topk(self.k, dim=1, largest=False).indices        # [B, k]
        return best.gather(1, top // bs) * bs + top % bs


def _two_smallest(values: torch.Tensor) -> torch.Tensor:
    """Column indices [B, 2] of each row's two smallest values.

    Why not ``topk(2)``, nor ``argmin``: on rows of 50 to 200 values torch's CPU ``min``
    with indices was the fastest of the three (2-core CPU, torch 2.13: 98 against 197 and
    160 us on [1024, 47])."""
    first = values.min(dim=1, keepdim=True).indices
    rest = values.scatter(1, first, float("inf"))
    return torch.cat((first, rest.min(dim=1, keepdim=True).indices), dim=1)


def nearest_two(x: torch.Tensor, X: torch.Tensor, candidates: torch.Tensor | None = None
                ) -> torch.Tensor:
    """Indices [B, 2] of the nearest and second-nearest rows of ``X`` [n, D] to each ``x``.

    ``candidates`` [B, c], when given (an index's answer), are ranked instead of all of X;
    either way the final order comes from directly computed distances."""
    if candidates is None:
        candidates = ExactSearch(X).candidates(x)
    diff = x[:, None, :] - X[candidates]                                # [B, c, D]
    d2 = (diff * diff).sum(dim=2)
    order = d2.argsort(dim=1, stable=True)[:, :2]
    best = candidates.gather(1, order)
    if best.shape[1] == 1:  # a single training reading: both neighbours are it
        best = best.expand(-1, 2)
    return best


def project(x: torch.Tensor, X: torch.Tensor, Y: torch.Tensor, pair: torch.Tensor,
            clip: bool = False) -> torch.Tensor:
    """``y = y' + alpha (y'' - y')`` for the neighbour pairs ``pair`` [B, 2]; [B, k]."""
    return _along(x, X[pair[:, 0]], X[pair[:, 1]], Y[pair[:, 0]], Y[pair[:, 1]], clip)


def _along(x, x1, x2, y1, y2, clip):
    """The rule itself: alpha of x on the line x1 -> x2 (0 where x1 == x2), carried to y."""
    seg = x2 - x1
    seg2 = (seg * seg).sum(dim=1)
    dot = ((x - x1) * seg).sum(dim=1)
    alpha = torch.where(seg2 > 0, dot / torch.where(seg2 > 0, seg2, 1.0), 0.0)
    if clip:
        alpha = alpha.clamp(0.0, 1.0)
    return y1 + alpha[:, None] * (y2 - y1)


def _translate(x, X, Y, candidates, clip):
    """nearest_two + project with one gather of the candidate rows (the hot path)."""
    if candidates.shape[1] != 2:
        return project(x, X, Y, nearest_two(x, X, candidates), clip)
    near = X[candidates]                                     # [B, 2, D]
    rel = x[:, None, :] - near
    d2 = (rel * rel).sum(dim=2)
    swap = d2[:, 1] < d2[:, 0]                               # order the pair on exact distance
    i1 = torch.where(swap, candidates[:, 1], candidates[:, 0])
    i2 = torch.where(swap, candidates[:, 0], candidates[:, 1])
    x1 = torch.where(swap[:, None], near[:, 1], near[:, 0])
    x2 = torch.where(swap[:, None], near[:, 0], near[:, 1])
    return _along(x, x1, x2, Y[i1], Y[i2], clip)


def line_projection(x: torch.Tensor, X: torch.Tensor, Y: torch.Tensor, clip: bool = False,
                    search=None, chunk_size: int | None = None) -> torch.Tensor:
    """Translate new readings into the embedding by the paper's rule (SPEC step 3).

    Parameters
    ----------
    x : Tensor [B, D]
        New readings.
    X : Tensor [n, D]
        The training readings the embedding was fitted on.
    Y : Tensor [n, k]
        Their images.
    clip : bool
        Clip ``alpha`` to [0, 1] (off in the paper).
    search : optional
        A prepared neighbour search over ``X`` with ``candidates(x) -> [B, c]``:
        ``ExactSearch(X)`` (the default, built per call) or ``ann.FaissIndex``.
    chunk_size : int, optional
        Readings per chunk; by default 1024, fewer when ``n`` is large (scores <= 32 MiB).

    Returns
    -------
    Tensor [B, k], on ``x``'s device and in ``Y``'s dtype.
    """
    if x.ndim != 2 or X.ndim != 2 or Y.ndim != 2:
        raise ValueError(f"line_projection expects x [B, D], X [n, D], Y [n, k]; got "
                         f"{list(x.shape)}, {list(X.shape)}, {list(Y.shape)}")
    if x.shape[1] != X.shape[1] or X.shape[0] != Y.shape[0] or X.shape[0] == 0:
        raise ValueError(f"line_projection: shapes do not match: x {list(x.shape)}, "
                         f"X {list(X.shape)}, Y {list(Y.shape)}")
    X = X.to(device=x.device, dtype=x.dtype)
    Y = Y.to(device=x.device)
    search = search or ExactSearch(X)
    chunk = chunk_size or max(1, min(_CHUNK_ROWS, _SCORES_PER_CHUNK // X.shape[0]))
    out = []
    for start in range(0, x.shape[0], chunk):
        xc = x[start:start + chunk]
        out.append(_translate(xc, X, Y, search.candidates(xc), clip))
    if not out:
        return torch.empty(0, Y.shape[1], device=x.device, dtype=Y.dtype)
    return torch.cat(out) if len(out) > 1 else out[0]
