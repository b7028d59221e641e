"""The 2D sonar world: arenas, ray casting, motion, episodes, and a torchrl env."""

from embedrl.lazy import exports

# The names below load on first use (PEP 562), not with the package: the command line is
# checked by this package's plain-Python modules (``physics``, ``arena_file``, ``faults``,
# ``generate``) before torch loads; and ``SonarEnv`` pulls in torchrl and tensordict (over a
# second of imports) that the evolution loop never needs.
_EXPORTS = {
    "Arena": "embedrl.sim.arena",
    "ArenaError": "embedrl.sim.arena_file",
    "cast_sonar": "embedrl.sim.sonar",
    "sensor_offsets": "embedrl.sim.sonar",
    "sensor_subset": "embedrl.sim.sonar",
    "Episodes": "embedrl.sim.world",
    "bumped": "embedrl.sim.world",
    "move": "embedrl.sim.world",
    "random_free_poses": "embedrl.sim.world",
    "run_episodes": "embedrl.sim.world",
    "Physics": "embedrl.sim.physics",
    "SonarEnv": "embedrl.sim.env",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = exports(__name__, _EXPORTS)
