# python -m embedrl.rl: PPO on the same robots and inputs as the evolution app (the arena,
# embedding, sim and collect groups are shared), with its own rl group.
defaults:
  - arena: one_obstacle
  - embedding: isomap
  - sim: default
  - collect: default
  - rl: default
  - logger: none
  - _self_

sensors: 72
dim: 2
runs: 3              # independent PPO runs, one after the other (run r: SeedSequence(seed) child r)
seed: 0
device: cpu
method: ${rl.name}.${method:${hydra:runtime.choices.embedding},${sensors},${dim},ibp,0,off,none,0,null,0,line,cma,${oc.select:collect.seed,0},${oc.select:collect.sensors,72}}
sweep_name: rl

hydra:
  run:
    dir: outputs/rl/${arena_folder:}/${method}/seed${seed}
  sweep:
    dir: multirun/${sweep_name}
    subdir: ${arena_folder:}/${method}/seed${seed}
  job:
    name: embedrl-rl
    chdir: false
