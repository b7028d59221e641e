"""embedrl: evolutionary robot learning with pluggable manifold embeddings.

The folders follow the pipeline of the paper:
``sim`` (the 2D sonar world), ``embedding`` (manifold learning + translation),
``policy`` (the Instance-Based Policy), ``evolution`` (the loop and its optimizers),
``app`` (the Hydra entry point) and ``report`` (figures and tables).
"""

# The pins of portable mode go into the environment before numpy, torch or numba can load
# (embedrl.portable imports nothing else): importing embedrl first is what pins a process.
# Under ``python -m embedrl...`` the package loads while Python still locates the module
# (sys.argv[0] is "-m" then), so every command's own ``portable=`` is read here, once.
import sys as _sys  # noqa: E402

from embedrl import portable as _portable  # noqa: E402

if _sys.argv[:1] == ["-m"]:
    _portable.configure(_sys.argv[1:])
    _sys.argv[1:] = _portable.command_argv(_sys.argv[1:])
else:
    _portable.configure()

# the resolvers the configs name (${method:...}: a run folder's name), wherever a config is
# composed or loaded
import embedrl.names  # noqa: E402, F401

__version__ = "0.1.0"
