"""embedrl: evolutionary robot learning with pluggable manifold embeddings.

The folders follow the pipeline of the paper:
``sim`` (the 2D sonar world), ``embedding`` (manifold learning + translation),
``policy`` (the Instance-Based Policy), ``evolution`` (the loop and its optimizers),
``app`` (the Hydra entry point) and ``report`` (figures and tables).
"""

# the resolvers the configs name (${method:...}: a run folder's name), wherever a config is
# composed or loaded
import embedrl.names  # noqa: E402, F401

__version__ = "0.1.0"
