"""Compile the fast loop's kernels into numba's on-disk cache, once, before the test workers
start (conftest.py runs this under ``make test``'s xdist): otherwise each worker, and each
process a test starts before the cache is written, compiles them again (some 20 s of CPU
each on a clean clone).  Every variant the suite runs: raw readings and the line
projection, faults, recorded paths, lap skipping on and off, an evolved allocation."""


from embedrl.config import compose
from embedrl.evolution.engine import Engine
from embedrl.evolution.evaluate import evaluate, fault_keys
from embedrl.evolution.loop import first_population
from embedrl.evolution.spec import RunSpec
from embedrl.policy import IBP
from embedrl.policy.allocation import Allocation
from embedrl.sim import Arena, Physics
from embedrl.sim.faults import Faults

SMALL = ["arena=one_obstacle", "dim=2", "collect.pool=1000", "collect.n_d=100"]
physics = Physics(max_steps=40)
for name, sensors in (("identity", 6), ("isomap", 6)):
    cfg = compose([f"embedding={name}", f"sensors={sensors}", *SMALL])
    emb, _ = RunSpec.from_config(cfg).fitted_embedding()
    arena = Arena.from_config(cfg.arena)
    policy = IBP(5, emb.dim)
    _, genomes = first_population(cfg.es, policy.n_params, 0, 1)
    keys = fault_keys(0, 1, 1, genomes.shape[0], arena.starts.shape[0])
    for kw in ({}, {"record": True}, {"engine": Engine(kind="fast", laps="off")},
               {"faults": Faults("dead", p=0.1), "fault_keys": keys}):
        evaluate(genomes, arena=arena, sensors=sensors, embedding=emb, policy=policy,
                 physics=physics, **{"engine": Engine(kind="fast"), **kw})
policy = Allocation(3, 2)
_, genomes = first_population(cfg.es, policy.n_params, 0, 1)
evaluate(genomes, arena=arena, sensors=3, embedding=None, policy=policy, physics=physics,
         engine=Engine(kind="fast"))
