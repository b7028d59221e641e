"""Approximate nearest neighbours for large training sets, through faiss (``faiss-cpu``).

The paper used locality-sensitive hashing; faiss's HNSW graph is the maintained
equivalent and far more accurate at the same speed, so we do not hand-write hashing.
The index only proposes candidates: ``nearest_two`` still picks the final pair on exact
distances, so an answer is wrong only when the true neighbour is missing from them."""

from __future__ import annotations

import numpy as np

from embedrl import lazy

# lazy: torch on first use; the command line builds this class to check its parameters
torch = lazy.module("torch")


class FaissIndex:
    """An HNSW index over the training readings ``X`` [n, D].

    Parameters
    ----------
    X : Tensor [n, D]
    candidates : int
        Neighbours asked of faiss per query (re-ranked exactly afterwards).
    ef_search, m : int
        HNSW's search breadth and graph degree (recall against speed).
    """

    def __init__(self, X: torch.Tensor, candidates: int = 8, ef_search: int = 32, m: int = 16):
        try:
            # lazy: faiss comes with the ann extra; without it, a line says what to install
            import faiss
        except ImportError:
            raise ImportError("neighbors='approx' needs faiss: pip install faiss-cpu "
                              "(or use neighbors='exact')") from None
        data = np.ascontiguousarray(X.detach().cpu().numpy(), dtype=np.float32)
        self.index = faiss.IndexHNSWFlat(data.shape[1], m)
        self.index.hnsw.efConstruction = 64
        self.index.add(data)
        self.index.hnsw.efSearch = ef_search
        self.k = min(candidates, data.shape[0])

    def candidates(self, x: torch.Tensor) -> torch.Tensor:
        """[B, k] candidate indices for the queries ``x`` [B, D], on ``x``'s device."""
        q = np.ascontiguousarray(x.detach().cpu().numpy(), dtype=np.float32)
        _, idx = self.index.search(q, self.k)
        idx = torch.from_numpy(idx)
        # faiss marks missing results with -1 (tiny graphs); fall back to the first hit
        idx = torch.where(idx < 0, idx[:, :1], idx)
        return idx.to(x.device)
