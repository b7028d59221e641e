"""The 2D sonar world: arenas, ray casting, motion, episodes, and a torchrl env."""

from embedrl.sim.arena import Arena, ArenaError
from embedrl.sim.sonar import cast_sonar, sensor_offsets, sensor_subset
from embedrl.sim.world import Episodes, Physics, bumped, move, random_free_poses, run_episodes

__all__ = ["Arena", "ArenaError", "SonarEnv", "cast_sonar", "sensor_offsets", "sensor_subset",
           "Episodes", "Physics", "bumped", "move", "random_free_poses", "run_episodes"]


def __getattr__(name):
    # SonarEnv pulls in torchrl and tensordict (over a second of imports) that the evolution
    # loop never needs: import it on first use only
    if name == "SonarEnv":
        from embedrl.sim.env import SonarEnv
        return SonarEnv
    raise AttributeError(f"module 'embedrl.sim' has no attribute {name!r}")
