"""Embeddings: manifold learning on sonar readings, and the paper's translation of new ones.

    from embedrl.embedding import make_embedding
    emb = make_embedding("isomap", dim=2).fit(readings)   # readings [n, D] in [0, 1]
    y = emb.transform(new_readings)                      # [B, D] -> [B, 2]
"""

from embedrl.lazy import exports

# The names below load on first use (PEP 562), not with the package: composing a config reads
# the plugins' search path (``embedding.plugins``), and the command line is checked before
# torch loads, which ``base.Embedding`` needs.
_EXPORTS = {
    "Embedding": "embedrl.embedding.base",
    "EmbeddingCheckError": "embedrl.embedding.check",
    "check_embedding": "embedrl.embedding.check",
    "PluginError": "embedrl.embedding.plugins",
    "line_projection": "embedrl.embedding.projection",
    "available": "embedrl.embedding.registry",
    "make_embedding": "embedrl.embedding.registry",
    "register": "embedrl.embedding.registry",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = exports(__name__, _EXPORTS)
