"""embedrl: evolutionary robot learning with pluggable manifold embeddings.

The folders follow the pipeline of the paper:
``sim`` (the 2D sonar world), ``embedding`` (manifold learning + translation),
``policy`` (the Instance-Based Policy), ``evolution`` (CMA-ES loop),
``app`` (the Hydra entry point) and ``report`` (figures and tables).
"""

__version__ = "0.1.0"
