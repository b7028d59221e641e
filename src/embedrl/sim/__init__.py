"""The 2D sonar world: arenas, ray casting, motion, episodes, and a torchrl env."""

from embedrl.sim.arena import Arena, ArenaError
from embedrl.sim.env import SonarEnv
from embedrl.sim.sonar import cast_sonar, sensor_offsets, sensor_subset
from embedrl.sim.world import Episodes, Physics, bumped, move, random_free_poses, run_episodes

__all__ = ["Arena", "ArenaError", "SonarEnv", "cast_sonar", "sensor_offsets", "sensor_subset",
           "Episodes", "Physics", "bumped", "move", "random_free_poses", "run_episodes"]
