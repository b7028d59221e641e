"""Embeddings: manifold learning on sonar readings, and the paper's translation of new ones.

    from embedrl.embedding import make_embedding
    emb = make_embedding("isomap", dim=2).fit(readings)   # readings [n, D] in [0, 1]
    y = emb.transform(new_readings)                      # [B, D] -> [B, 2]
"""

from embedrl.embedding.base import Embedding
from embedrl.embedding.check import EmbeddingCheckError, check_embedding
from embedrl.embedding.plugins import PluginError
from embedrl.embedding.projection import line_projection
from embedrl.embedding.registry import available, make_embedding, register

__all__ = ["Embedding", "EmbeddingCheckError", "PluginError", "available", "check_embedding",
           "line_projection", "make_embedding", "register"]
